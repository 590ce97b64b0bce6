/* SPDX-License-Identifier: MIT */
#include "qfilter/fx_predict.h"

#include <math.h>

#include "fx_inline.h"
#include "predict_plan.h"

qf_status qf_fx_predict_init(qf_fx_predict *p, const qf_fx_predict_settings *settings)
{
    if (!p) return QF_ERR_NULL;
    const qf_predict_settings *s = settings ? settings : &qf_predict_defaults;
    if (qfi_predict_check(s) != QF_OK) return QF_ERR_PARAM;
    p->settings = *s;
    p->tau_q24 = (int32_t)lrint((double)s->tau * 16777216.0);
    const int n = s->trace;
    /* binomial C(n-1, k) by Pascal's rule in double (exact to n = 57 and
     * within 1e-16 beyond), normalised, then Q1.30 */
    double w[QF_MAX_TRACE];
    for (int k = 0; k < n; k++)
        w[k] = 1.0;
    if (s->weights == QF_TRACE_BINOMIAL)
        for (int row = 1; row < n; row++)
            for (int k = row - 1; k >= 1; k--)
                w[k] += w[k - 1];
    double sum = 0.0;
    for (int k = 0; k < n; k++)
        sum += w[k];
    for (int k = 0; k < QF_MAX_TRACE; k++)
        p->w[k] = k < n ? (int32_t)lrint(w[k] / sum * 1073741824.0) : 0;
    p->w16 = qfi_fx_taps16(p->w, n);
    qf_fx_predict_reset(p);
    return QF_OK;
}

void qf_fx_predict_reset(qf_fx_predict *p)
{
    if (!p) return;
    const qf_fx_vec3 zero = {0, 0, 0};
    const int n = p->settings.trace >= 1 && p->settings.trace <= QF_MAX_TRACE ? p->settings.trace
                                                                              : QF_MAX_TRACE;
    for (int k = 0; k < 2 * n; k++) {
        p->v[k] = zero;
        p->dp[k] = qfi_fx_pos(0, 0, 0);
    }
    p->head = 0;
    p->count = 0;
    p->started = 0;
    p->q_last = QF_FX_QUAT_IDENTITY;
    p->p_last = qfi_fx_pos(0, 0, 0);
    p->vbar = zero;
    p->dbar = qfi_fx_pos(0, 0, 0);
    p->last.q = QF_FX_QUAT_IDENTITY;
    p->last.p = p->p_last;
}

static int32_t madd_tau(int32_t base, int32_t tau_q24, int32_t d)
{
    return qfi_fx_sat32((int64_t)base + ((qfi_fx_mul64(tau_q24, d)) >> 24));
}

static void extrapolate(qf_fx_predict *p)
{
    p->last.q = qfi_fx_mul_unit(p->q_last, qfi_fx_exp_scaled(p->vbar, p->tau_q24));
    p->last.p = qfi_fx_pos(madd_tau(p->p_last.x, p->tau_q24, p->dbar.x),
                           madd_tau(p->p_last.y, p->tau_q24, p->dbar.y),
                           madd_tau(p->p_last.z, p->tau_q24, p->dbar.z));
}

qf_status qf_fx_predict_step(qf_fx_predict *p, qf_status upstream, const qf_fx_pose *in,
                             qf_fx_pose *out)
{
    if (!p || !in || !out) return QF_ERR_NULL;
    if (upstream == QF_ERR_NULL || upstream == QF_ERR_PARAM) return upstream;
    if (upstream >= QF_REJECT_NONFINITE && upstream <= QF_REJECT_LOST) {
        *out = p->last;
        return upstream;
    }
    const int n = p->settings.trace;
    if (!p->started || upstream == QF_RESET_JUMP || upstream == QF_RESET_GAP) {
        qf_fx_predict_reset(p);
        p->started = 1;
        p->q_last = in->q;
        p->p_last = in->p;
    } else {
        const qf_fx_vec3 v = qfi_fx_log(qfi_fx_between_unit(p->q_last, in->q));
        const qf_fx_pos d = qfi_fx_pos(qfi_fx_sat32((int64_t)in->p.x - p->p_last.x),
                                       qfi_fx_sat32((int64_t)in->p.y - p->p_last.y),
                                       qfi_fx_sat32((int64_t)in->p.z - p->p_last.z));
        QFI_PREDICT_APPEND(p, in, v, d, n);
        /* weights are >= 0 and sum to 1: each weighted sum stays within its
         * format. The logs (|v| <= pi/2) by split products in int32; the
         * displacements (up to the whole int32 range) by exact products. */
        const qf_fx_vec3 *vv = &p->v[p->head + 1];
        const qf_fx_pos *dd = &p->dp[p->head + 1];
        p->vbar = qfi_fx_tap_sum32(p->w, vv, n, 30);
        p->dbar = qfi_fx_pos_tap_sum(p->w, dd, n, p->w16);
    }
    extrapolate(p);
    *out = p->last;
    if (upstream == QF_OK && p->count < n) return QF_WARMUP;
    return upstream;
}
