/* SPDX-License-Identifier: MIT */
#include "qfilter/predict.h"

#include "lane4.h"
#include "predict_plan.h"
#include "quat_fast.h"

const qf_predict_settings qf_predict_defaults = {1.0f, 5, QF_TRACE_BINOMIAL};

/* qf_status_is_* of status.c, inlined: three calls a step saved */
static inline int status_is_error(qf_status s) { return s == QF_ERR_NULL || s == QF_ERR_PARAM; }
static inline int status_is_reject(qf_status s)
{
    return s >= QF_REJECT_NONFINITE && s <= QF_REJECT_LOST;
}
static inline int status_is_reset(qf_status s) { return s == QF_RESET_JUMP || s == QF_RESET_GAP; }

qf_status qf_predict_init(qf_predict *p, const qf_predict_settings *settings)
{
    if (!p) return QF_ERR_NULL;
    const qf_predict_settings *s = settings ? settings : &qf_predict_defaults;
    if (qfi_predict_check(s) != QF_OK) return QF_ERR_PARAM;
    p->settings = *s;
    int n = s->trace;
    /* binomial weights C(n-1, k) by Pascal's rule in place, then normalise */
    for (int k = 0; k < n; k++)
        p->w[k] = 1.0f;
    if (s->weights == QF_TRACE_BINOMIAL) {
        for (int row = 1; row < n; row++)
            for (int k = row - 1; k >= 1; k--)
                p->w[k] += p->w[k - 1];
    }
    float sum = 0.0f;
    for (int k = 0; k < n; k++)
        sum += p->w[k];
    for (int k = 0; k < n; k++)
        p->w[k] /= sum;
    for (int k = 0; k < QF_MAX_TRACE; k++) {
        float w = k < n ? p->w[k] : 0.0f;
        p->w4[k] = qfi_lane4(w, w, w, w);
    }
    qf_predict_reset(p);
    return QF_OK;
}

/* A restart on (q, x), started or not: no displacement seen yet. No
 * history to clear: the sums run over the `count` displacements seen
 * since the restart only. The missing ones count as zero (at rest), and as
 * the sums go oldest first, skipping leading zero terms gives the same
 * float result as adding them (+0 + w * 0 = +0), so a restart costs the
 * same few stores whatever the trace length. */
static void restart(qf_predict *p, qf_quat q, qf_vec3 x, int started)
{
    p->head = 0;
    p->count = 0;
    p->still = 0;
    p->started = started;
    p->q_last = q;
    p->p_last = x;
    p->vbar = p->dbar = qfi_lane4(0.0f, 0.0f, 0.0f, 0.0f);
}

void qf_predict_reset(qf_predict *p)
{
    if (!p) return;
    restart(p, QF_QUAT_IDENTITY, qfi_vec3(0.0f, 0.0f, 0.0f), 0);
    p->last.q = p->q_last;
    p->last.p = p->p_last;
}

/* written through a pointer: no pose returned by value and copied again */
static void extrapolate(const qf_predict *p, float tau, qf_pose *out)
{
    out->q = qfi_mul(p->q_last, qfi_exp_small(qfi_v3_scale(qfi_vec3_lane4(p->vbar), tau)));
    out->p = qfi_v3_madd(p->p_last, tau, qfi_vec3_lane4(p->dbar));
}

qf_status qf_predict_step(qf_predict *p, qf_status upstream, const qf_pose *in, qf_pose *out)
{
    if (!p || !in || !out) return QF_ERR_NULL;
    if (status_is_error(upstream)) return upstream;
    if (status_is_reject(upstream)) {
        *out = p->last;
        return upstream;
    }
    int n = p->settings.trace;
    if (!p->started || status_is_reset(upstream)) {
        restart(p, in->q, in->p, 1);
    } else {
        /* append the newest displacement of the filtered signal */
        qf_lane4 v = qfi_lane4_vec3(qfi_log_small(qfi_between(p->q_last, in->q)));
        qf_lane4 d = qfi_lane4_vec3(qfi_v3_sub(in->p, p->p_last));
        QFI_PREDICT_APPEND(p, in, v, d, n);
        /* all four lanes are stored, so compilers keep the sums 4-wide; the
         * window [head + 1, head + n] ends in the count entries written since
         * the restart (see restart) */
        const int skip = n - p->count;
        p->vbar = qfi_lane4_weighted_sum_vec(&p->w4[skip], &p->v[p->head + 1 + skip], p->count);
        /* orientation-only streams: while every position displacement in
         * the window is exactly zero the sum is +0, so it is not formed */
        const int still = d.v[0] == 0.0f && d.v[1] == 0.0f && d.v[2] == 0.0f;
        p->still = still ? (p->still < n ? p->still + 1 : n) : 0;
        if (p->still >= p->count)
            p->dbar = qfi_lane4(0.0f, 0.0f, 0.0f, 0.0f);
        else
            p->dbar =
                qfi_lane4_weighted_sum_vec(&p->w4[skip], &p->dp[p->head + 1 + skip], p->count);
    }
    extrapolate(p, p->settings.tau, &p->last);
    *out = p->last;
    if (upstream == QF_OK && p->count < n) return QF_WARMUP;
    return upstream;
}

qf_status qf_predict_peek(const qf_predict *p, float tau, qf_pose *out)
{
    if (!p || !out) return QF_ERR_NULL;
    if (!(tau >= 0.0f && tau <= QFI_PREDICT_MAX_TAU)) return QF_ERR_PARAM;
    if (p->started)
        extrapolate(p, tau, out);
    else
        *out = p->last;
    return QF_OK;
}
