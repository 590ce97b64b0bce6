/* SPDX-License-Identifier: MIT */
#include "qfilter/fx_chain.h"

#include <math.h>

#include "fx_inline.h"

int qf_fx_family_supported(qf_family family)
{
    return family == QF_FILTER_NONE || family == QF_FILTER_SPFIR || family == QF_FILTER_EPFIR ||
           family == QF_FILTER_DES || family == QF_FILTER_KALMAN || family == QF_FILTER_ONEEURO ||
           family == QF_FILTER_ADAPTIVE;
}

qf_status(qf_fx_chain_init)(qf_fx_chain *ch, const qf_config *c)
{
    if (!ch || !c) return QF_ERR_NULL;
    if (!qf_fx_family_supported(c->family)) return QF_ERR_PARAM;
    qf_status st = QF_ERR_PARAM;
    ch->family = c->family;
    ch->predict = c->predict;
    switch (c->family) {
    case QF_FILTER_NONE: {
        qf_none_settings s = c->s.none;
        s.guard = c->guard;
        st = qf_fx_none_init(&ch->f.none, &s);
        break;
    }
    case QF_FILTER_SPFIR: {
        qf_spfir_settings s = c->s.spfir;
        s.guard = c->guard;
        st = qf_fx_spfir_init(&ch->f.spfir, &s);
        break;
    }
    case QF_FILTER_EPFIR: {
        qf_epfir_settings s = c->s.epfir;
        s.guard = c->guard;
        st = qf_fx_epfir_init(&ch->f.epfir, &s);
        break;
    }
    case QF_FILTER_DES: {
        qf_des_settings s = c->s.des;
        s.guard = c->guard;
        st = qf_fx_des_init(&ch->f.des, &s);
        break;
    }
    case QF_FILTER_KALMAN: {
        qf_kalman_settings s = c->s.kalman;
        s.guard = c->guard;
        st = qf_fx_kalman_init(&ch->f.kalman, &s);
        break;
    }
    case QF_FILTER_ONEEURO: {
        qf_oneeuro_settings s = c->s.oneeuro;
        s.guard = c->guard;
        st = qf_fx_oneeuro_init(&ch->f.oneeuro, &s);
        break;
    }
    case QF_FILTER_ADAPTIVE: { /* the incremental form only: direct is QF_ERR_PARAM */
        qf_adaptive_settings s = c->s.adaptive;
        s.guard = c->guard;
        st = qf_fx_adaptive_init(&ch->f.adaptive, &s);
        break;
    }
    default:
        break;
    }
    if (st != QF_OK) return st;
    if (c->predict) return qf_fx_predict_init(&ch->predictor, &c->predictor);
    return QF_OK;
}

qf_status qf_fx_chain_init_abi(qf_fx_chain *ch, const qf_config *c, int abi_version, int max_taps,
                               int max_trace, size_t chain_size, size_t config_size)
{
    if (!ch || !c) return QF_ERR_NULL;
    if (qf_abi_check_(abi_version, max_taps, max_trace) != QF_OK ||
        chain_size != sizeof(qf_fx_chain) || config_size != sizeof(qf_config)) {
        /* the first two members in every build: step and reset then refuse it */
        ch->family = QF_FILTER_COUNT;
        ch->predict = 0;
        return QF_ERR_ABI;
    }
    return (qf_fx_chain_init)(ch, c);
}

void qf_fx_chain_reset(qf_fx_chain *ch)
{
    if (!ch) return;
    switch (ch->family) {
    case QF_FILTER_NONE:
        qf_fx_none_reset(&ch->f.none);
        break;
    case QF_FILTER_SPFIR:
        qf_fx_spfir_reset(&ch->f.spfir);
        break;
    case QF_FILTER_EPFIR:
        qf_fx_epfir_reset(&ch->f.epfir);
        break;
    case QF_FILTER_DES:
        qf_fx_des_reset(&ch->f.des);
        break;
    case QF_FILTER_KALMAN:
        qf_fx_kalman_reset(&ch->f.kalman);
        break;
    case QF_FILTER_ONEEURO:
        qf_fx_oneeuro_reset(&ch->f.oneeuro);
        break;
    case QF_FILTER_ADAPTIVE:
        qf_fx_adaptive_reset(&ch->f.adaptive);
        break;
    default:
        break;
    }
    if (ch->predict) qf_fx_predict_reset(&ch->predictor);
}

static qf_status family_step(qf_fx_chain *ch, const qf_fx_sample *in, qf_fx_pose *out)
{
    switch (ch->family) {
    case QF_FILTER_NONE:
        return qf_fx_none_step(&ch->f.none, in, out);
    case QF_FILTER_SPFIR:
        return qf_fx_spfir_step(&ch->f.spfir, in, out);
    case QF_FILTER_EPFIR:
        return qf_fx_epfir_step(&ch->f.epfir, in, out);
    case QF_FILTER_DES:
        return qf_fx_des_step(&ch->f.des, in, out);
    case QF_FILTER_KALMAN:
        return qf_fx_kalman_step(&ch->f.kalman, in, out);
    case QF_FILTER_ONEEURO:
        return qf_fx_oneeuro_step(&ch->f.oneeuro, in, out);
    case QF_FILTER_ADAPTIVE:
        return qf_fx_adaptive_step(&ch->f.adaptive, in, out);
    default:
        return QF_ERR_PARAM;
    }
}

qf_status qf_fx_chain_step(qf_fx_chain *ch, const qf_fx_sample *in, qf_fx_pose *out)
{
    if (!ch || !in || !out) return QF_ERR_NULL;
    qf_fx_pose mid;
    qf_status st = family_step(ch, in, &mid);
    if (qf_status_is_error(st)) return st;
    if (!ch->predict) {
        *out = mid;
        return st;
    }
    return qf_fx_predict_step(&ch->predictor, st, &mid, out);
}

qf_status qf_fx_chain_last(const qf_fx_chain *ch, qf_fx_pose *out)
{
    if (!ch || !out) return QF_ERR_NULL;
    if (ch->predict) {
        *out = ch->predictor.last;
        return QF_OK;
    }
    switch (ch->family) {
    case QF_FILTER_NONE:
        *out = ch->f.none.last;
        break;
    case QF_FILTER_SPFIR:
        *out = ch->f.spfir.last;
        break;
    case QF_FILTER_EPFIR:
        *out = ch->f.epfir.last;
        break;
    case QF_FILTER_DES:
        *out = ch->f.des.last;
        break;
    case QF_FILTER_KALMAN:
        *out = ch->f.kalman.last;
        break;
    case QF_FILTER_ONEEURO:
        *out = ch->f.oneeuro.last;
        break;
    case QF_FILTER_ADAPTIVE:
        *out = ch->f.adaptive.last;
        break;
    default:
        return QF_ERR_PARAM;
    }
    return QF_OK;
}

static const qf_fx_guard *chain_guard(const qf_fx_chain *ch)
{
    switch (ch->family) {
    case QF_FILTER_SPFIR:
        return &ch->f.spfir.guard;
    case QF_FILTER_EPFIR:
        return &ch->f.epfir.guard;
    case QF_FILTER_DES:
        return &ch->f.des.guard;
    case QF_FILTER_KALMAN:
        return &ch->f.kalman.guard;
    case QF_FILTER_ONEEURO:
        return &ch->f.oneeuro.guard;
    case QF_FILTER_ADAPTIVE:
        return &ch->f.adaptive.guard;
    default:
        return &ch->f.none.guard;
    }
}

qf_status qf_fx_chain_step_float(qf_fx_chain *ch, const qf_sample *in, qf_pose *out)
{
    if (!ch || !in || !out) return QF_ERR_NULL;
    qf_fx_sample s;
    qf_fx_pose o;
    qf_status st;
    if (in->flags & QF_SAMPLE_LOST) {
        st = QF_REJECT_LOST;
    } else {
        st = qf_fx_sample_from_float(in, &s);
        if (st == QF_REJECT_NONFINITE && (in->flags & QF_SAMPLE_POSITION)) {
            /* the float guard tests q's norm before the position */
            qf_fx_quat q;
            if (qf_fx_quat_from_float(in->q, &q) == QF_OK) {
                const qf_status n = qf_fx_guard_norm_status(chain_guard(ch), q);
                if (n != QF_OK) st = n;
            }
        }
    }
    if (st != QF_OK) {
        qf_fx_chain_last(ch, &o);
        qf_fx_pose_to_float(&o, out);
        return st;
    }
    st = qf_fx_chain_step(ch, &s, &o);
    if (!qf_status_is_error(st)) qf_fx_pose_to_float(&o, out);
    return st;
}

size_t qf_fx_chain_sizeof(void) { return sizeof(qf_fx_chain); }

qf_status qf_fx_chain_run_float(qf_fx_chain *ch, const qf_sample *in, size_t n, qf_pose *out,
                                int32_t *status)
{
    if (!ch || (n && (!in || !out || !status))) return QF_ERR_NULL;
    for (size_t i = 0; i < n; i++) {
        const qf_status st = qf_fx_chain_step_float(ch, &in[i], &out[i]);
        if (qf_status_is_error(st)) return st;
        status[i] = (int32_t)st;
    }
    return QF_OK;
}
