/* SPDX-License-Identifier: MIT */
/*
 * Fixed-point 1€ filter on SO(3) (qfilter/oneeuro.h, docs/filters.md "1€
 * filter on SO(3)", Casiez et al. 2012). Settings: qf_oneeuro_settings (the
 * same keys and validation). Per accepted sample, dt = t_i - t_{i-1} > 0 ns:
 *     ω  = 2 log(q̂⁻¹ q_i) / dt,  ω̂ ← ω̂ + α(d_cutoff)(ω − ω̂)
 *     f_c = min_cutoff + β|ω̂|,   q̂ ← q̂ exp(α(f_c) log(q̂⁻¹ q_i))
 * and the linear 1€ on positions with beta_position.
 *
 * Formats: q̂ Q1.30; the half-angle lag log(q̂⁻¹ q_i) Q3.28 (|.| <= π/2);
 * ω̂ int64 Q28 rad/s (|ω| <= π / 1 ns < 2^31.6 rad/s, so |ω̂| < 2^59.6 in
 * Q28); p̂ Q11.20; v̂ int64 Q20 m/s, each component of v = (p - p̂)/dt
 * saturated to ±2^61 (2.2e12 m/s; reached only by metres per nanosecond).
 * The cutoff terms 1/dt, |ω̂|, r = 2π f dt and 1/(1 + r) are mantissa/
 * exponent numbers (src/fx_recip.h: 32-bit mantissa, int32 exponent,
 * integer-only), so every accepted setting (cutoffs up to 1e30 Hz, any
 * finite β) and every dt (up to 2^64 ns with the gap check off) is
 * covered without overflow: α = 1 − 1/(1 + r) in Q1.30. Extremes: β|ω̂|
 * huge -> 1/(1 + r) < 2^-31 -> α = 1 (the float filter's cap gives 1 too);
 * dt tiny (r < 2^-31) -> α = 0 where the float α is below 5e-10.
 */
#ifndef QFILTER_FX_ONEEURO_H
#define QFILTER_FX_ONEEURO_H

#include "qfilter/fx_guard.h"
#include "qfilter/oneeuro.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef qf_oneeuro_settings qf_fx_oneeuro_settings;
extern const qf_fx_oneeuro_settings qf_fx_oneeuro_defaults;

/* A positive number m 2^e (m in [2^31, 2^32), or 0): the settings'
 * coefficients of the cutoff, converted once at init. */
typedef struct qf_fx_oneeuro_coef {
    uint32_t m;
    int32_t e;
} qf_fx_oneeuro_coef;

typedef struct qf_fx_oneeuro {
    qf_fx_guard guard;
    qf_oneeuro_settings settings;
    /* 2π f 1e-9 per ns of dt for d_cutoff and min_cutoff, and 2π β 1e-9,
     * 2π beta_position 1e-9 per (rad/s or m/s) and ns */
    qf_fx_oneeuro_coef k_d, k_min, k_beta, k_beta_p;
    int position_live;    /* p̂, v̂ hold a position track since the (re)start */
    int64_t omega_hat[3]; /* smoothed angular velocity, Q28 rad/s */
    int64_t v_hat[3];     /* smoothed linear velocity, Q20 m/s */
    qf_fx_pose last;      /* q̂, p̂: the output */
} qf_fx_oneeuro;

qf_status qf_fx_oneeuro_init(qf_fx_oneeuro *f, const qf_fx_oneeuro_settings *settings);
void qf_fx_oneeuro_reset(qf_fx_oneeuro *f);
qf_status qf_fx_oneeuro_step(qf_fx_oneeuro *f, const qf_fx_sample *in, qf_fx_pose *out);
/* Keys of qf_oneeuro_set: min_cutoff, beta, d_cutoff, beta_position. */
qf_status qf_fx_oneeuro_set(qf_fx_oneeuro_settings *s, const char *key, const char *value);

#ifdef __cplusplus
}
#endif
#endif
