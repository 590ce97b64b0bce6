/* SPDX-License-Identifier: MIT */
/* libFuzzer target: the filter chain (issue 15). Random samples through
 * every registered family, with and without the predictor, in the float
 * chain and, for the families it has, the fixed-point chain: quaternion and
 * position components over the whole float range (raw bit patterns: every
 * exponent, NaN, Inf, subnormals) or near-unit quaternions built from the
 * bytes, and timestamps either raw int64 or small signed steps (so both
 * ordinary streams and wild jumps, repeats and reversals occur). Every
 * output must be a finite unit quaternion and a finite position, every
 * status a known one and never an error; with the predictor, a peek too.
 *
 * Input: byte 0 picks the chain (family, predictor, float/fixed, settings
 * variant), then records of REC bytes, one sample each. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "qfilter/fx_chain.h"
#include "qfilter/qfilter.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* per family: the defaults, then settings at the edges of what init accepts */
static const char *const variants[QF_FILTER_COUNT][4] = {
    {"", "max_gap_ms=0 max_jump=0", "unit_tolerance=0.99", "max_gap_ms=9e9"},
    {"", "kernel=1e5,-99998,1 future=1", "binomial=32", "asymmetric=20 max_gap_ms=0"},
    {"", "kernel=1e5,-99998,1 future=0", "binomial=32", "kernel=1,-3,3 max_gap_ms=0"},
    {"", "alpha=0.99999994 tau=64", "alpha=1e-7 tau=64 interp=lerp", "tau=0 max_gap_ms=0"},
    {"", "model=ca process=1e12 measure=1e-12 tau=64", "model=cv process=1e-12 measure=1e12",
     "model=ca tau=64 max_gap_ms=0"},
    {"", "beta=3e38 beta_position=3e38 d_cutoff=1e30 min_cutoff=1e30",
     "min_cutoff=1e-30 beta=0 beta_position=0", "max_gap_ms=0"},
    {"", "slow_ramp=32 fast_binomial=31 ahead=64 speed_lo=0 speed_hi=180",
     "slow=1e5,-99998,1 slow_ahead=64 fast_ahead=64 speed_lo=0 speed_hi=0",
     "max_gap_ms=0 form=incremental"},
};
static const char *const predictors[4] = {"", "predict=1.5 trace=4", "predict=64 trace=64",
                                          "predict=64 trace=1 trace_weights=uniform"};

#define REC 30 /* bytes per sample */

static float f32_of(const uint8_t *b)
{
    float f;
    memcpy(&f, b, sizeof f);
    return f;
}

static void check_pose(const qf_pose *o)
{
    const float c[7] = {o->q.w, o->q.x, o->q.y, o->q.z, o->p.x, o->p.y, o->p.z};
    for (int k = 0; k < 7; k++)
        if (!isfinite(c[k])) abort();
    const double n = sqrt((double)o->q.w * o->q.w + (double)o->q.x * o->q.x +
                          (double)o->q.y * o->q.y + (double)o->q.z * o->q.z);
    if (!(fabs(n - 1.0) < 1e-5)) abort();
}

static void check_status(qf_status st)
{
    if (qf_status_is_error(st)) abort();
    if (!(st == QF_OK || st == QF_WARMUP || qf_status_is_reset(st) || qf_status_is_reject(st)))
        abort();
}

static qf_chain fchain;
static qf_fx_chain xchain;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) return 0;
    const uint8_t sel = data[0];
    const qf_family fam = (qf_family)(sel % QF_FILTER_COUNT);
    const int variant = (sel / QF_FILTER_COUNT) % 4;
    const int pred = (sel / (QF_FILTER_COUNT * 4)) % 4;
    const int fx = (sel / (QF_FILTER_COUNT * 16)) % 2 && qf_fx_family_supported(fam);
    char text[256];
    strcpy(text, qf_family_name(fam));
    strcat(text, " ");
    strcat(text, variants[fam][variant]);
    strcat(text, " ");
    strcat(text, predictors[pred]);
    qf_config c;
    if (qf_config_defaults(&c, QF_FILTER_NONE) != QF_OK) abort();
    if (qf_config_parse(&c, text, NULL) != QF_OK) abort(); /* every variant is valid */
    const qf_status si = fx ? qf_fx_chain_init(&xchain, &c) : qf_chain_init(&fchain, &c);
    if (si == QF_ERR_PARAM && fx) return 0; /* outside the fixed-point bounds: fine */
    if (si != QF_OK) abort();

    int64_t t = 0;
    for (size_t off = 1; off + REC <= size; off += REC) {
        const uint8_t *r = data + off;
        const uint8_t mode = r[0];
        qf_sample s;
        memset(&s, 0, sizeof s);
        /* time: raw int64, or a signed 16-bit step scaled by 2^(0..31) ns */
        if (mode & 1) {
            memcpy(&s.t_ns, r + 2, 8);
        } else {
            int16_t step;
            memcpy(&step, r + 2, 2);
            const uint64_t d = (uint64_t)(int64_t)step << (r[4] & 31);
            s.t_ns = (int64_t)((uint64_t)t + d); /* wraps like the clock would */
        }
        t = s.t_ns;
        /* quaternion: raw floats, or unit from three angles times 1 +- 2^-k */
        if (mode & 2) {
            s.q = (qf_quat){f32_of(r + 10), f32_of(r + 14), f32_of(r + 18), f32_of(r + 22)};
        } else {
            const double a = r[10] * (6.283185307179586 / 256.0), b = r[11] * 0.0122718463;
            const double h = r[12] * (3.141592653589793 / 256.0);
            const double scale = 1.0 + ((r[13] & 1) ? -1.0 : 1.0) * ldexp(1.0, -(r[13] >> 3));
            const double ax = sin(b) * cos(a), ay = sin(b) * sin(a), az = cos(b);
            s.q = (qf_quat){(float)(scale * cos(h)), (float)(scale * sin(h) * ax),
                            (float)(scale * sin(h) * ay), (float)(scale * sin(h) * az)};
        }
        /* position: raw floats (the whole range), or within +-2^k of 0 */
        s.p = (qf_vec3){f32_of(r + 14), f32_of(r + 18), f32_of(r + 22)};
        if ((mode & 12) == 4) {
            const int e = r[26] & 63; /* up to 2^63: across QF_POSITION_MAX (2^39.9) */
            s.p = (qf_vec3){ldexpf((float)(int8_t)r[27] / 128.0f, e),
                            ldexpf((float)(int8_t)r[28] / 128.0f, e),
                            ldexpf((float)(int8_t)r[29] / 128.0f, e)};
        }
        s.flags = (mode & 16 ? QF_SAMPLE_POSITION : 0) | (mode & 224 ? 0 : QF_SAMPLE_LOST);
        if (mode & 64) s.flags = QF_SAMPLE_POSITION;
        qf_pose out;
        const qf_status st =
            fx ? qf_fx_chain_step_float(&xchain, &s, &out) : qf_chain_step(&fchain, &s, &out);
        check_status(st);
        check_pose(&out);
        if (!fx && c.predict) {
            const float tau = (float)(r[1] % 65);
            if (qf_chain_peek(&fchain, tau, &out) != QF_OK) abort();
            check_pose(&out);
        }
        if (r[1] == 255) { /* now and then a reset */
            if (fx)
                qf_fx_chain_reset(&xchain);
            else
                qf_chain_reset(&fchain);
        }
    }
    return 0;
}
