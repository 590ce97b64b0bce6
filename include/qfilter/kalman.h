/* SPDX-License-Identifier: MIT */
/*
 * Linear Kalman filter on quaternion components (thesis §4.3.3, eq. 4.3–4.6,
 * §5.2.3), with a constant-velocity (cv: q, v) or constant-acceleration
 * (ca: q, v, a) model per component, the transition of eq. 4.4
 * (q <- q + v, v <- v + a, a <- a), H selecting q, Q = process·I,
 * R = measure·I, P0 = measure·I. The output is renormalised onto the unit
 * sphere, optionally predicted tau samples ahead with the model itself:
 * normalise(x_q + tau x_v + tau(tau-1)/2 x_a).
 *
 * Because Q, R and P0 are multiples of the identity and every component has
 * the same model, the 8- (cv) or 12-state (ca) covariance is block diagonal
 * with one shared 2x2 / 3x3 block: the filter keeps that block only
 * (symmetric, 3 or 6 numbers) and one small state vector per quaternion
 * and position component. This is exactly the full filter (tests/py/
 * test_kalman_oracle.py checks it against filterpy with the full matrices).
 *
 * Settings keys for qf_kalman_set():
 *   model=cv|ca   motion model (default cv; the thesis found no clear
 *                 advantage of ca, §5.2.3)
 *   process=Q     process noise magnitude, 1e-12 <= Q <= 1e12 (default 1e-3)
 *   measure=R     measurement noise magnitude, 1e-12 <= R <= 1e12
 *                 (default 1e-1)
 *   tau=T         model prediction in samples, 0 <= T <= 64 (default 0)
 * The defaults lie in the ranges the thesis evaluates (Q 3e-4..2e-2,
 * R 1e-2..1). The gains depend on Q/R only; Q/R = 1e-2 gives the cv
 * steady-state gains (0.369, 0.079): white-noise variance x0.29, no lag on
 * a constant-velocity ramp, about the smoothing of des alpha=0.25.
 * Warm-up length 1: the first sample after a (re)start is already "ok".
 */
#ifndef QFILTER_KALMAN_H
#define QFILTER_KALMAN_H

#include "qfilter/guard.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum qf_kalman_model {
    QF_KALMAN_CV = 0, /* per component (q, v): 8 states */
    QF_KALMAN_CA = 1  /* per component (q, v, a): 12 states */
} qf_kalman_model;

typedef struct qf_kalman_settings {
    qf_kalman_model model;
    float process; /* Q = process·I */
    float measure; /* R = measure·I, also P0 = measure·I */
    float tau;     /* model prediction, samples ahead, 0..64 */
    qf_guard_settings guard;
} qf_kalman_settings;

/* cv, process 1e-3, measure 1e-1, tau 0, guard defaults. */
extern const qf_kalman_settings qf_kalman_defaults;

typedef struct qf_kalman {
    qf_guard guard;
    qf_kalman_settings settings;
    /* The shared covariance block, upper triangle row by row:
     * cv (p00, p01, p11), ca (p00, p01, p02, p11, p12, p22). */
    float P[6];
    float xq[4], xv[4], xa[4]; /* state per quaternion component (w,x,y,z) */
    float pq[4], pv[4], pa[4]; /* state per position component (x, y, z, 0: four
                                  lanes for SIMD) */
    float tau_v, tau_a;        /* output weights tau and tau(tau-1)/2 */
    int pos_started;           /* positions filtered since the last (re)start */
    qf_pose last;              /* previous output, repeated on rejection */
} qf_kalman;

qf_status qf_kalman_init(qf_kalman *f, const qf_kalman_settings *settings);
void qf_kalman_reset(qf_kalman *f);
qf_status qf_kalman_step(qf_kalman *f, const qf_sample *in, qf_pose *out);
/* Keys model, process, measure, tau (see above); QF_ERR_PARAM for unknown
 * keys or out-of-range values, *s unchanged then. */
qf_status qf_kalman_set(qf_kalman_settings *s, const char *key, const char *value);

#ifdef __cplusplus
}
#endif
#endif
