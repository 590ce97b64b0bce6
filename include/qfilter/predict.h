/* SPDX-License-Identifier: MIT */
/*
 * Prediction by velocity extrapolation (thesis §4.3.2), composable after any
 * filter:
 *     vbar_i = sum_{m=-n}^{-1} w_m v_{i+m},   v_j = log(q_j^-1 q_{j+1})
 *     qhat_i = q_i exp(tau · vbar_i)
 * over the last n displacements of the FILTERED signal (predict after noise
 * reduction). tau is in samples and may be fractional. Weights are binomial
 * (order n-1) or uniform, normalised to sum 1. Positions: the same weighted
 * mean of linear displacements, p + tau · dbar.
 *
 * Warm-up: missing displacements count as zero (at rest) and the status is
 * QF_WARMUP until n displacements were seen after a (re)start.
 */
#ifndef QFILTER_PREDICT_H
#define QFILTER_PREDICT_H

#include "qfilter/kernel.h"
#include "qfilter/types.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum qf_trace_weights { QF_TRACE_BINOMIAL = 0, QF_TRACE_UNIFORM = 1 } qf_trace_weights;

typedef struct qf_predict_settings {
    float tau;                /* samples ahead, 0 <= tau <= 64 */
    int trace;                /* n displacements, 1..QF_MAX_TRACE */
    qf_trace_weights weights; /* distribution of w */
} qf_predict_settings;

/* tau 1, trace 5, binomial. */
extern const qf_predict_settings qf_predict_defaults;

typedef struct qf_predict {
    /* the scalars first: Thumb-2 loads reach only ~1 KiB past a base
     * register, so fields behind the arrays would cost an address add each */
    qf_predict_settings settings;
    int head;
    int count;
    int started;
    int still;      /* newest position displacements that were exactly 0 */
    qf_quat q_last; /* last filtered input */
    qf_vec3 p_last;
    qf_lane4 vbar, dbar;           /* current weighted means (x, y, z, 0) */
    qf_pose last;                  /* last output */
    qf_lane4 w4[QF_MAX_TRACE];     /* the weights in every lane */
    qf_lane4 v[2 * QF_MAX_TRACE];  /* displacement history (layout internal) */
    qf_lane4 dp[2 * QF_MAX_TRACE]; /* position displacement history */
    float w[QF_MAX_TRACE];         /* weights, oldest first */
} qf_predict;

qf_status qf_predict_init(qf_predict *p, const qf_predict_settings *settings);
void qf_predict_reset(qf_predict *p);
/* Feed one filtered pose with the status its filter returned: rejected
 * statuses repeat the previous output, resets restart the history. Returns
 * the upstream status, or QF_WARMUP while the trace fills (when upstream is
 * QF_OK). in and out may be the same pose. */
qf_status qf_predict_step(qf_predict *p, qf_status upstream, const qf_pose *in, qf_pose *out);
/* Run without commit: extrapolate the current state by tau samples (any
 * tau >= 0), e.g. to the display time of the next frame. State untouched. */
qf_status qf_predict_peek(const qf_predict *p, float tau, qf_pose *out);

#ifdef __cplusplus
}
#endif
#endif
