/* SPDX-License-Identifier: MIT */
/*
 * Firmware for port/cortex-m/trace_step.py: runs one chain (QFT_SPEC,
 * fixed point by default) over the profiling input, each timed step
 * between two empty marker calls the tracer finds by address. Not part of
 * the profiling firmware; built only by trace_step.py.
 */
#include "profile_data.h"
#include "qfilter/fx_chain.h"

#ifndef QFT_SPEC
#define QFT_SPEC "spfir kernel=1,4,6,4,1 predict=2 trace=5"
#endif

/* out of line and with a side effect, so every step has both markers */
__attribute__((noinline)) void qft_begin(unsigned i) { __asm__ volatile("" ::"r"(i) : "memory"); }
__attribute__((noinline)) void qft_end(void) { __asm__ volatile("" ::: "memory"); }

#ifdef QFT_FLOAT
/* trace_step.py --float: the float chain, the profiling firmware's timed call */
static qf_chain chain;

int main(void)
{
    qf_config cfg;
    qf_config_defaults(&cfg, QF_FILTER_NONE);
    if (qf_config_parse(&cfg, QFT_SPEC, NULL) != QF_OK) return 3;
    if (qf_chain_init(&chain, &cfg) != QF_OK) return 4;
    for (unsigned i = 0; i < qfp_input_count; i++) {
        qf_pose o;
        qft_begin(i);
        qf_chain_step(&chain, &qfp_input[i], &o);
        qft_end();
    }
    return 0;
}
#else
static qf_fx_chain chain;

int main(void)
{
    qf_config cfg;
    qf_config_defaults(&cfg, QF_FILTER_NONE);
    if (qf_config_parse(&cfg, QFT_SPEC, NULL) != QF_OK) return 3;
    if (qf_fx_chain_init(&chain, &cfg) != QF_OK) return 4;
    for (unsigned i = 0; i < qfp_input_count; i++) {
        qf_fx_sample s;
        if (qf_fx_sample_from_float(&qfp_input[i], &s) != QF_OK) continue; /* not timed either */
        qf_fx_pose o;
        qft_begin(i);
        qf_fx_chain_step(&chain, &s, &o);
        qft_end();
    }
    return 0;
}
#endif
