/* SPDX-License-Identifier: MIT */
/*
 * Internal: the predictor's settings rules (§4.3.2), one copy for the float
 * predictor (predict.c) and the fixed-point one (fx_predict.c).
 */
#ifndef QFILTER_PREDICT_PLAN_H
#define QFILTER_PREDICT_PLAN_H

#include "qfilter/predict.h"

/* Look-ahead bound in samples: beyond it extrapolation is guesswork. */
#define QFI_PREDICT_MAX_TAU 64.0f

/* QF_OK if tau is in [0, 64], trace in [1, QF_MAX_TRACE] and the weights a
 * known kind; else QF_ERR_PARAM (NaN tau included). */
static inline qf_status qfi_predict_check(const qf_predict_settings *s)
{
    if (!(s->tau >= 0.0f && s->tau <= QFI_PREDICT_MAX_TAU)) return QF_ERR_PARAM;
    if (s->trace < 1 || s->trace > QF_MAX_TRACE) return QF_ERR_PARAM;
    if (s->weights != QF_TRACE_BINOMIAL && s->weights != QF_TRACE_UNIFORM) return QF_ERR_PARAM;
    return QF_OK;
}

/* Append the newest displacements of the filtered pose *in (v of the
 * orientation, d of the position) to predictor p's trace, in either number
 * type: the ring holds each entry twice so the trace is contiguous (oldest
 * at head + 1, newest at head + n); p->count, the displacements since the
 * restart, grows to n. A macro, so each build's step compiles to its own
 * types as written out. */
#define QFI_PREDICT_APPEND(p, in, v, d, n)                                                         \
    do {                                                                                           \
        (p)->head = (p)->head + 1 == (n) ? 0 : (p)->head + 1;                                      \
        (p)->v[(p)->head] = (p)->v[(p)->head + (n)] = (v);                                         \
        (p)->dp[(p)->head] = (p)->dp[(p)->head + (n)] = (d);                                       \
        (p)->q_last = (in)->q;                                                                     \
        (p)->p_last = (in)->p;                                                                     \
        if ((p)->count < (n)) (p)->count++;                                                        \
    } while (0)

#endif
