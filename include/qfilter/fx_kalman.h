/* SPDX-License-Identifier: MIT */
/*
 * Fixed-point Kalman filter on quaternion components (qfilter/kalman.h,
 * thesis eq. 4.3–4.6). The shared covariance block is data-independent: it
 * runs in float exactly as the float filter runs it (process and measure
 * span 1e-12..1e12, which no fixed-point format holds) and the gains go to
 * Q1.30; once the float recursion reaches its fixed point or a 2-cycle (P
 * bit-identical to the one one or two steps before: 40-210 samples after
 * a restart for the settings tried; the ca recursion ends in a 2-cycle of
 * last-bit flips) it stops with the last gains, and every later step is
 * integer-only. States x_q, x_v, x_a in Q1.30, saturating; the innovation is saturated to int32
 * before the gain multiplies it. Position states are int64 with 26
 * fractional bits (velocity and acceleration integrate every sample: at the
 * output's Q11.20 their rounding would accumulate to ~1e-5 m), the
 * innovation clamped to +-32 m, velocity and acceleration to +-1024 m per
 * sample (per sample^2). Output
 * normalise(x_q + tau x_v + tau(tau-1)/2 x_a) with tau Q7.24 and
 * tau(tau-1)/2 Q17.14, in int64. A position output outside Q11.20 restarts
 * the position states on the input, as the float filter does on overflow.
 */
#ifndef QFILTER_FX_KALMAN_H
#define QFILTER_FX_KALMAN_H

#include "qfilter/fx_guard.h"
#include "qfilter/kalman.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef qf_kalman_settings qf_fx_kalman_settings;
extern const qf_fx_kalman_settings qf_fx_kalman_defaults;

typedef struct qf_fx_kalman {
    qf_fx_guard guard;
    qf_kalman_settings settings;
    float P[6];        /* shared covariance block (kalman.h) */
    float P_before[6]; /* P two steps ago (the float recursion may end in a 2-cycle) */
    int converged;     /* P reached its float fixed point or 2-cycle: gains frozen */
    int32_t k[3];      /* gains, Q1.30 */
    int32_t xq[4], xv[4], xa[4];
    int64_t pq[3], pv[3], pa[3]; /* positions: m, m/sample, m/sample^2 x 2^26 */
    int32_t tau_v_q24;           /* tau */
    int32_t tau_a_q14;           /* tau (tau - 1) / 2 (ca) */
    int pos_started;
    qf_fx_pose last;
} qf_fx_kalman;

qf_status qf_fx_kalman_init(qf_fx_kalman *f, const qf_fx_kalman_settings *settings);
void qf_fx_kalman_reset(qf_fx_kalman *f);
qf_status qf_fx_kalman_step(qf_fx_kalman *f, const qf_fx_sample *in, qf_fx_pose *out);
qf_status qf_fx_kalman_set(qf_fx_kalman_settings *s, const char *key, const char *value);

#ifdef __cplusplus
}
#endif
#endif
