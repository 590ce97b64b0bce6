/* SPDX-License-Identifier: MIT */
/*
 * The input guard of the fixed-point build: the rules of qfilter/guard.h
 * (docs/filters.md) on Q1.30 quaternions. Settings are the float
 * qf_guard_settings, converted once at init (cos of the half jump and the
 * squared-norm window in Q58/Q60). Samples in fixed point cannot hold NaN
 * or Inf; qf_fx_sample_from_float() returns those rejections before a
 * sample reaches the guard.
 */
#ifndef QFILTER_FX_GUARD_H
#define QFILTER_FX_GUARD_H

#include "qfilter/fx.h"
#include "qfilter/guard.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct qf_fx_guard {
    qf_guard_settings settings;
    int64_t cos_half_jump_q60; /* dot below this: reset_jump; INT64_MIN when off */
    uint64_t norm2_lo_q58;     /* (1 - unit_tolerance)^2, at least 1e-12 */
    uint64_t norm2_hi_q58;     /* (1 + unit_tolerance)^2 */
    uint64_t max_gap_u;        /* UINT64_MAX when off */
    int started;
    int64_t t_prev_ns;
    qf_fx_quat q_prev; /* last accepted, unit, sign-aligned */
    int has_position;
    qf_fx_pos p_prev;
    int run;          /* restarted-timeline candidates in a row (guard.h rule 5) */
    int64_t t_run_ns; /* time of the newest of them */
} qf_fx_guard;

/* Same validation as qf_guard_init; NULL selects qf_guard_defaults. */
qf_status qf_fx_guard_init(qf_fx_guard *g, const qf_guard_settings *settings);
void qf_fx_guard_reset(qf_fx_guard *g);
/* Admit one sample (rules of guard.h); on acceptance *q is unit and
 * sign-aligned and *p the position to filter, on rejection nothing is
 * written and the guard is untouched. */
qf_status qf_fx_guard_admit(qf_fx_guard *g, const qf_fx_sample *in, qf_fx_quat *q, qf_fx_pos *p);
/* The norm part of the rules alone: QF_OK, QF_REJECT_ZERO or
 * QF_REJECT_NONUNIT (the float guard tests the norm before a position's
 * finiteness; the float adapters need that order). */
qf_status qf_fx_guard_norm_status(const qf_fx_guard *g, qf_fx_quat q);

#ifdef __cplusplus
}
#endif
#endif
