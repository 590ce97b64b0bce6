/* SPDX-License-Identifier: MIT */
/*
 * Fixed-point speed-adaptive filter (qfilter/adaptive.h, docs/filters.md),
 * the incremental form only (form=incremental, what qf-tune writes): one
 * displacement w_i = log(q_{i-1}^-1 q_i) a step, the weights of the knots
 * in the displacement basis B^(j) (computed at init, in double, from the
 * float family's A^(j)), blended at the measured speed and applied as
 *     out = q_i exp( sum_j B_j(v) w_{i-j} ),  p_i + sum_j B_j(v) (p_{i-j} - p_{i-j-1}).
 * Settings and keys are the float family's (qf_adaptive_settings,
 * qf_adaptive_set). form=direct (the float default, n logs a step) has no
 * fixed-point build: init returns QF_ERR_PARAM.
 *
 * Formats: w Q3.28 (|w| <= pi/2, short arc); B^(j) and the differences
 * D^(j) = B^(j+1) - B^(j) Q4.27; the blend t Q1.30; the speed measure
 * u = |w_{i-L} + ... + w_{i-L-M+1}| Q6.25 (<= M pi/2 < 51 rad), compared
 * with the knots scaled to it at init (u_j = s_j M / 2, the float filter's
 * v = 2u/M), so the step has no division: t = (u - u_j) m_j 2^-sh_j with
 * m_j 2^-sh_j = 1/(u_{j+1} - u_j). Position differences Q11.20, saturated
 * (a jump of 2048 m or more between two samples is clipped).
 * Bounds (QF_ERR_PARAM otherwise): every |B^(j)_m| < 7.99 and every
 * sum_m |B^(j)_m| < 15.9, so the blend (|D| < 16 in Q4.27) and the int64
 * sums (15.9 x 2^27 x 2^31 < 2^62) cannot overflow. When every knot has
 * sum |B| <= 9.9 (smoothing and short look-aheads: qf-tune's fits) the
 * tangent sum runs in int32 split products into Q4.27 (|w| <= pi/2, so
 * the sum stays below 9.9 pi/2 < 16 rad), else in exact int64 products;
 * a tangent beyond the Q3.28 range (8 rad a component) is exponentiated as
 * exp(2^s (e / 2^s)) with the angle reduced in int64 (qf_fx_quat_exp_scaled).
 * Positions are exact int64 products.
 */
#ifndef QFILTER_FX_ADAPTIVE_H
#define QFILTER_FX_ADAPTIVE_H

#include "qfilter/adaptive.h"
#include "qfilter/fx_guard.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef qf_adaptive_settings qf_fx_adaptive_settings;

typedef struct qf_fx_adaptive {
    qf_fx_guard guard;
    int n;      /* displacements per step */
    int window; /* n + 1 samples (warm-up) */
    int head, count, position_started;
    int speed_window, speed_lag;
    int knot_count;
    int sum32;                              /* every sum |B^(j)| <= 9.9: int32 tangent sums */
    int32_t knot_u[QF_ADAPTIVE_MAX_KNOTS];  /* s_j M / 2, Q6.25 rad */
    int32_t span_m[QF_ADAPTIVE_MAX_KNOTS];  /* 1/(u_{j+1} - u_j) = m 2^-sh; 0: a step */
    int32_t span_sh[QF_ADAPTIVE_MAX_KNOTS]; /* the shift of t = (u - u_j) m >> sh, Q1.30 */
    /* B^(j)_{n-1-m} at [j][m], window order (oldest displacement first), Q4.27 */
    int32_t b[QF_ADAPTIVE_MAX_KNOTS][QF_ADAPTIVE_MAX_TAPS];
    int32_t d[QF_ADAPTIVE_MAX_KNOTS - 1][QF_ADAPTIVE_MAX_TAPS]; /* B^(j+1) - B^(j), Q4.27 */
    qf_fx_quat prev_q;                                          /* previous accepted sample */
    qf_fx_pos prev_p;                                           /* its position */
    qf_fx_vec3 omega[2 * QF_ADAPTIVE_MAX_TAPS]; /* displacements, newest at head, twice */
    qf_fx_pos dp[2 * QF_ADAPTIVE_MAX_TAPS];     /* p_j - p_{j-1}, likewise */
    qf_fx_pose last;
} qf_fx_adaptive;

/* NULL settings: qf_adaptive_defaults in the incremental form. */
qf_status qf_fx_adaptive_init(qf_fx_adaptive *f, const qf_fx_adaptive_settings *settings);
void qf_fx_adaptive_reset(qf_fx_adaptive *f);
qf_status qf_fx_adaptive_step(qf_fx_adaptive *f, const qf_fx_sample *in, qf_fx_pose *out);
qf_status qf_fx_adaptive_set(qf_fx_adaptive_settings *s, const char *key, const char *value);

#ifdef __cplusplus
}
#endif
#endif
