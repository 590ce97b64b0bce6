/* SPDX-License-Identifier: MIT */
/*
 * Internal: the Kalman family's plan, the part that does not depend on the
 * number type of the states: the shared covariance recursion on the
 * per-component block P1 (kalman.c's header comment derives it) and its
 * start value, and the settings rules. Both builds run it in float, so the float filter (kalman.c)
 * and the fixed-point one (fx_kalman.c) compute bit-identical gains.
 */
#ifndef QFILTER_KALMAN_PLAN_H
#define QFILTER_KALMAN_PLAN_H

#include "qfilter/kalman.h"

#define QFI_KALMAN_MAX_TAU 64.0f

/* qf_kalman_defaults and qf_fx_kalman_defaults (model, process, measure,
 * tau, guard) */
#define QFI_KALMAN_DEFAULTS QF_KALMAN_CV, 1e-3f, 1e-1f, 0.0f, QF_GUARD_DEFAULTS_INIT

/* Noise magnitudes are kept far from float under/overflow: P stays within a
 * few orders of magnitude of them. */
#define QFI_KALMAN_MIN_NOISE 1e-12f
#define QFI_KALMAN_MAX_NOISE 1e12f

static inline int qfi_kalman_noise_valid(float v)
{
    return v >= QFI_KALMAN_MIN_NOISE && v <= QFI_KALMAN_MAX_NOISE;
}

/* The settings rules of both builds. */
static inline int qfi_kalman_settings_valid(const qf_kalman_settings *s)
{
    return (s->model == QF_KALMAN_CV || s->model == QF_KALMAN_CA) &&
           qfi_kalman_noise_valid(s->process) && qfi_kalman_noise_valid(s->measure) &&
           s->tau >= 0.0f && s->tau <= QFI_KALMAN_MAX_TAU;
}

/* P1 = measure·I: cv (p00, p01, p11) in P[0..2], ca (p00, p01, p02, p11,
 * p12, p22) in P[0..5]; the unused entries of cv zero. */
static inline void qfi_kalman_covariance_start(float P[6], qf_kalman_model model, float measure)
{
    P[0] = measure;
    P[1] = P[2] = 0.0f;
    if (model == QF_KALMAN_CA) {
        P[3] = measure;
        P[4] = 0.0f;
        P[5] = measure;
    } else {
        P[2] = measure;
        P[3] = P[4] = P[5] = 0.0f;
    }
}

/* One predict + update of P1 (cv, 2x2); the gain k (k[2] = 0). */
static inline void qfi_kalman_covariance_cv(float P[6], float process, float measure, float k[3])
{
    /* A1 P1 A1^T + process·I with A1 = [1 1; 0 1] */
    const float a00 = P[0] + 2.0f * P[1] + P[2] + process;
    const float a01 = P[1] + P[2];
    const float a11 = P[2] + process;
    const float inv_s = 1.0f / (a00 + measure);
    k[0] = a00 * inv_s;
    k[1] = a01 * inv_s;
    k[2] = 0.0f;
    /* P1 - k (P1 e0)^T, symmetric */
    P[0] = a00 - k[0] * a00;
    P[1] = a01 - k[0] * a01;
    P[2] = a11 - k[1] * a01;
}

/* The same for ca (3x3). */
static inline void qfi_kalman_covariance_ca(float P[6], float process, float measure, float k[3])
{
    /* A1 P1 A1^T + process·I with A1 = [1 1 0; 0 1 1; 0 0 1] */
    const float p00 = P[0], p01 = P[1], p02 = P[2], p11 = P[3], p12 = P[4], p22 = P[5];
    const float a00 = p00 + 2.0f * p01 + p11 + process;
    const float a01 = p01 + p02 + p11 + p12;
    const float a02 = p02 + p12;
    const float a11 = p11 + 2.0f * p12 + p22 + process;
    const float a12 = p12 + p22;
    const float a22 = p22 + process;
    const float inv_s = 1.0f / (a00 + measure);
    k[0] = a00 * inv_s;
    k[1] = a01 * inv_s;
    k[2] = a02 * inv_s;
    P[0] = a00 - k[0] * a00;
    P[1] = a01 - k[0] * a01;
    P[2] = a02 - k[0] * a02;
    P[3] = a11 - k[1] * a01;
    P[4] = a12 - k[1] * a02;
    P[5] = a22 - k[2] * a02;
}

#endif
