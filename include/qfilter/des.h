/* SPDX-License-Identifier: MIT */
/*
 * Predictive double exponential smoothing (LaViola 2003; thesis eq. 4.7,
 * §5.2.2). See des.c for the exact form implemented and why.
 *
 * Two exponential smoothings of the sign-aligned quaternion components
 * (S, then S' of S) give a linear trend; the prediction tau samples ahead
 * is taken on that trend at floor(tau) and ceil(tau), renormalised, and the
 * two are interpolated by the fraction of tau: spherically (SDES, slerp) or
 * Euclidean (EDES, lerp + renormalise). Positions: the same smoothing and
 * trend, linear in tau. Memory: two quaternions (and two positions).
 *
 * Settings keys for qf_des_set():
 *   alpha=A          smoothing factor, 0 < A < 1 (default 0.3; smaller is
 *                    smoother; the thesis evaluates 0.1..0.4)
 *   tau=T            prediction in samples, 0 <= T <= 64, fractional ok
 *                    (default 1; the thesis evaluates 0..3)
 *   interp=slerp|lerp  interpolation between the floor/ceil predictions
 *                    (default slerp, LaViola's form; unused when T is whole)
 * Warm-up length 1: the first sample after a (re)start is already "ok".
 */
#ifndef QFILTER_DES_H
#define QFILTER_DES_H

#include "qfilter/guard.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum qf_interp {
    QF_INTERP_SLERP = 0, /* spherical: SDES */
    QF_INTERP_LERP = 1   /* Euclidean: lerp + renormalise, EDES */
} qf_interp;

typedef struct qf_des_settings {
    float alpha;      /* smoothing, 0 < alpha < 1 (smaller: smoother) */
    float tau;        /* samples ahead, 0 <= tau <= 64, fractional ok */
    qf_interp interp; /* between the floor(tau) and ceil(tau) predictions */
    qf_guard_settings guard;
} qf_des_settings;

/* alpha 0.3, tau 1, slerp, guard defaults. */
extern const qf_des_settings qf_des_defaults;

typedef struct qf_des {
    qf_guard guard;
    qf_des_settings settings;
    /* Derived at init, k = alpha / (1 - alpha): the prediction h samples
     * ahead is S + (1 + h k)(S - S'), so only the trend gains are kept. */
    float gain_lo;   /* 1 + floor(tau) k */
    float gain_hi;   /* 1 + ceil(tau) k */
    float gain_pos;  /* 1 + tau k (positions are linear in tau) */
    float rho;       /* tau - floor(tau) */
    float s[4];      /* S, single-smoothed quaternion components (w,x,y,z) */
    float s2[4];     /* S', double-smoothed */
    float sp[4];     /* S of positions (x, y, z, 0: four lanes for SIMD) */
    float sp2[4];    /* S' of positions (x, y, z, 0) */
    int pos_started; /* positions smoothed since the last (re)start */
    qf_pose last;    /* previous output, repeated on rejection */
} qf_des;

qf_status qf_des_init(qf_des *f, const qf_des_settings *settings);
void qf_des_reset(qf_des *f);
qf_status qf_des_step(qf_des *f, const qf_sample *in, qf_pose *out);
/* Keys alpha, tau, interp (see above); QF_ERR_PARAM for unknown keys or
 * out-of-range values, *s unchanged then. */
qf_status qf_des_set(qf_des_settings *s, const char *key, const char *value);

#ifdef __cplusplus
}
#endif
#endif
