/* SPDX-License-Identifier: MIT */
/*
 * Instruction-count driver for the FIR filters and the predictor: 1000 steps
 * of smooth small-step motion through qf_chain_step with the given settings.
 * Build and count (per step = Collected / 1000):
 *   make lib && cc -O2 -std=c99 -Iinclude tests/c/tool_fir_bench.c build/libqfilter.a -lm \
 *       -o build/tool_fir_bench
 *   valgrind --tool=callgrind --callgrind-out-file=/dev/null --toggle-collect=qf_spfir_step \
 *       build/tool_fir_bench "spfir"
 * (qf_epfir_step / qf_chain_step / qf_predict_step likewise).
 */
#include <math.h>
#include <stdio.h>

#include "qfilter/qfilter.h"

int main(int argc, char **argv)
{
    qf_config c;
    qf_config_defaults(&c, QF_FILTER_NONE);
    if (qf_config_parse(&c, argc > 1 ? argv[1] : "spfir", NULL) != QF_OK) return 1;
    static qf_chain ch;
    if (qf_chain_init(&ch, &c) != QF_OK) return 2;
    double acc = 0;
    for (int i = 0; i < 1000; i++) {
        double a = 0.01 * i + 0.002 * sin(i * 1.7);
        qf_sample s = {1000000LL * (i + 1),
                       {(float)cos(a / 2), (float)(sin(a / 2) * 0.6), (float)(sin(a / 2) * 0.8), 0},
                       {0, 0, 0},
                       0};
        qf_pose o;
        qf_chain_step(&ch, &s, &o);
        acc += o.q.w;
    }
    printf("%f\n", acc);
    return 0;
}
