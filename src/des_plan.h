/* SPDX-License-Identifier: MIT */
/*
 * Internal: the double exponential smoother's plan (eq. 4.7), the part that
 * does not depend on the number type: the settings rules and the
 * prediction gains, computed once in double; des.c rounds them to float,
 * fx_des.c to its fixed-point formats.
 */
#ifndef QFILTER_DES_PLAN_H
#define QFILTER_DES_PLAN_H

#include <math.h>

#include "qfilter/des.h"

#define QFI_DES_MAX_TAU 64.0f

/* qf_des_defaults and qf_fx_des_defaults (alpha, tau, interp, guard) */
#define QFI_DES_DEFAULTS 0.3f, 1.0f, QF_INTERP_SLERP, QF_GUARD_DEFAULTS_INIT

static inline int qfi_des_settings_valid(const qf_des_settings *s)
{
    return s->alpha > 0.0f && s->alpha < 1.0f && s->tau >= 0.0f && s->tau <= QFI_DES_MAX_TAU &&
           (s->interp == QF_INTERP_SLERP || s->interp == QF_INTERP_LERP);
}

/* Prediction tau = lo + rho samples ahead: gains 1 + lo k, 1 + hi k on the
 * two integer look-aheads blended by rho, and 1 + tau k for positions, with
 * k = alpha / (1 - alpha). In double: k grows without bound as alpha -> 1. */
typedef struct qfi_des_plan {
    double gain_lo, gain_hi, gain_pos, rho;
} qfi_des_plan;

static inline qfi_des_plan qfi_des_plan_make(const qf_des_settings *s)
{
    const double k = (double)s->alpha / (1.0 - (double)s->alpha);
    const double lo = floor((double)s->tau), hi = ceil((double)s->tau);
    qfi_des_plan p;
    p.gain_lo = 1.0 + lo * k;
    p.gain_hi = 1.0 + hi * k;
    p.gain_pos = 1.0 + (double)s->tau * k;
    p.rho = (double)s->tau - lo;
    return p;
}

#endif
