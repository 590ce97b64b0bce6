/* SPDX-License-Identifier: MIT */
/* The consumer of tests/cmake: filters one deterministic sequence through
 * float and fixed-point chains and prints an FNV-1a checksum of every output
 * bit, the same on the host and on Cortex-M (QEMU, semihosting). The input
 * uses only + - * / and sqrtf (correctly rounded everywhere), so every build
 * gets the same samples; tests/cmake/run.sh compares the checksums with the
 * Makefile build's. Exit 0 when every chain ran without an error status. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "qfilter/fx_chain.h"
#include "qfilter/qfilter.h"

#define N_SAMPLES 600

static uint32_t fnv(uint32_t h, uint32_t word)
{
    for (int b = 0; b < 4; b++) {
        h ^= (word >> (8 * b)) & 0xffu;
        h *= 16777619u;
    }
    return h;
}

static uint32_t bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

static uint32_t lcg_state = 12345u;
static float noise(void) /* in [-1, 1), exact in float */
{
    lcg_state = lcg_state * 1664525u + 1013904223u;
    return (float)(int32_t)(lcg_state >> 8 & 0xffffu) / 32768.0f - 1.0f;
}

static qf_sample sample(int k)
{
    /* a triangle wave of speed with a wobble, plus small noise */
    const float s = (float)(k % 200) / 100.0f - 1.0f;
    const float tri = s < 0.0f ? -s : s;
    float w = 1.0f, x = 0.6f * tri - 0.3f + 0.002f * noise(), y = 0.2f * s * s - 0.1f;
    float z = 0.05f * s + 0.002f * noise();
    const float inv = 1.0f / sqrtf(w * w + x * x + y * y + z * z);
    qf_sample out = {1000000LL + 8333333LL * k,
                     {w * inv, x * inv, y * inv, z * inv},
                     {0.5f * s, 0.25f * tri, 0.001f * noise()},
                     QF_SAMPLE_POSITION};
    return out;
}

static uint32_t fold(uint32_t h, qf_status st, const qf_pose *o)
{
    h = fnv(h, (uint32_t)st);
    h = fnv(h, bits(o->q.w));
    h = fnv(h, bits(o->q.x));
    h = fnv(h, bits(o->q.y));
    h = fnv(h, bits(o->q.z));
    h = fnv(h, bits(o->p.x));
    h = fnv(h, bits(o->p.y));
    return fnv(h, bits(o->p.z));
}

static union {
    qf_chain f;
    qf_fx_chain x;
} chain; /* one at a time: 16 KB of RAM on the micro:bit */

/* Checksum of one chain over the sequence; 0 with *ok = 0 on an error. */
static uint32_t run(const char *settings, int fx, int *ok)
{
    qf_config c;
    size_t err = 0;
    qf_status st = qf_config_defaults(&c, QF_FILTER_NONE);
    if (st == QF_OK) st = qf_config_parse(&c, settings, &err);
    if (st == QF_OK) st = fx ? qf_fx_chain_init(&chain.x, &c) : qf_chain_init(&chain.f, &c);
    if (st != QF_OK) {
        printf("chain %s%s init %s\n", fx ? "fx " : "", settings, qf_status_str(st));
        *ok = 0;
        return 0;
    }
    lcg_state = 12345u;
    uint32_t h = 2166136261u;
    for (int k = 0; k < N_SAMPLES; k++) {
        const qf_sample in = sample(k);
        qf_pose o;
        st = fx ? qf_fx_chain_step_float(&chain.x, &in, &o) : qf_chain_step(&chain.f, &in, &o);
        if (qf_status_is_error(st)) {
            printf("chain %s step %d %s\n", settings, k, qf_status_str(st));
            *ok = 0;
            return 0;
        }
        h = fold(h, st, &o);
    }
    printf("chain %s%s %08lx\n", fx ? "fx " : "", settings, (unsigned long)h);
    return h;
}

int main(void)
{
    static const char *const float_chains[] = {"none",
                                               "spfir predict=2 trace=5",
                                               "epfir",
                                               "des alpha=0.3 predict=1",
                                               "kalman model=cv process=0.001 measure=0.1",
                                               "oneeuro min_cutoff=1 beta=0.5"};
    static const char *const fx_chains[] = {"spfir", "kalman", "des alpha=0.3"};
    int ok = 1;
    uint32_t total = 2166136261u;
    printf("qfilter %s, QF_MAX_TAPS %d, QF_MAX_TRACE %d\n", qf_version(), QF_MAX_TAPS,
           QF_MAX_TRACE);
    for (size_t i = 0; i < sizeof float_chains / sizeof float_chains[0]; i++)
        total = fnv(total, run(float_chains[i], 0, &ok));
    for (size_t i = 0; i < sizeof fx_chains / sizeof fx_chains[0]; i++)
        total = fnv(total, run(fx_chains[i], 1, &ok));
#if QF_MAX_TAPS >= 17
    /* the adaptive family's defaults need 17 taps */
    printf("adaptive %08lx\n", (unsigned long)run("adaptive", 0, &ok));
#else
    qf_config c;
    const qf_status d = qf_config_defaults(&c, QF_FILTER_ADAPTIVE);
    const qf_status i = d == QF_OK ? qf_chain_init(&chain.f, &c) : d;
    printf("adaptive defaults with QF_MAX_TAPS %d: %s\n", QF_MAX_TAPS, qf_status_str(i));
    if (i != QF_ERR_PARAM) ok = 0;
    run("adaptive slow_ramp=4 fast_ramp=2 speed_window=2", 0, &ok);
#endif
    printf("total %08lx\n", (unsigned long)total);
    printf("%s\n", ok ? "consumer ok" : "consumer FAILED");
    return ok ? 0 : 1;
}
