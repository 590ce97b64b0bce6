/* SPDX-License-Identifier: MIT */
#include "qfilter/fx_chain.h"

#include <math.h>

#include "fx_inline.h"

int qf_fx_family_supported(qf_family family)
{
    switch (family) {
#define QF_FX_FAMILY(name, NAME, state) case QF_FILTER_##NAME:
#include "qfilter/fx_families.def"
#undef QF_FX_FAMILY
        return 1;
    default:
        return 0;
    }
}

qf_status(qf_fx_chain_init)(qf_fx_chain *ch, const qf_config *c)
{
    if (!ch || !c) return QF_ERR_NULL;
    if (!qf_fx_family_supported(c->family)) return QF_ERR_PARAM;
    qf_status st = QF_ERR_PARAM;
    ch->family = c->family;
    ch->predict = c->predict;
    switch (c->family) {
#define QF_FX_FAMILY(name, NAME, state)                                                            \
    case QF_FILTER_##NAME: {                                                                       \
        qf_fx_##name##_settings s = c->s.name;                                                     \
        s.guard = c->guard;                                                                        \
        st = qf_fx_##name##_init(&ch->f.name, &s);                                                 \
        break;                                                                                     \
    }
#include "qfilter/fx_families.def"
#undef QF_FX_FAMILY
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
#define QF_FX_FAMILY(name, NAME, state)                                                            \
    case QF_FILTER_##NAME:                                                                         \
        qf_fx_##name##_reset(&ch->f.name);                                                         \
        break;
#include "qfilter/fx_families.def"
#undef QF_FX_FAMILY
    default:
        break;
    }
    if (ch->predict) qf_fx_predict_reset(&ch->predictor);
}

static qf_status family_step(qf_fx_chain *ch, const qf_fx_sample *in, qf_fx_pose *out)
{
    switch (ch->family) {
#define QF_FX_FAMILY(name, NAME, state)                                                            \
    case QF_FILTER_##NAME:                                                                         \
        return qf_fx_##name##_step(&ch->f.name, in, out);
#include "qfilter/fx_families.def"
#undef QF_FX_FAMILY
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
#define QF_FX_FAMILY(name, NAME, state)                                                            \
    case QF_FILTER_##NAME:                                                                         \
        *out = ch->f.name.state last;                                                              \
        break;
#include "qfilter/fx_families.def"
#undef QF_FX_FAMILY
    default:
        return QF_ERR_PARAM;
    }
    return QF_OK;
}

static const qf_fx_guard *chain_guard(const qf_fx_chain *ch)
{
    switch (ch->family) {
#define QF_FX_FAMILY(name, NAME, state)                                                            \
    case QF_FILTER_##NAME:                                                                         \
        return &ch->f.name.state guard;
#include "qfilter/fx_families.def"
#undef QF_FX_FAMILY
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
