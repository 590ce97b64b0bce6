/* SPDX-License-Identifier: MIT */
#include "profile_fx.h"

qf_status qfp_fx_step(qf_fx_chain *ch, const qfp_counter *counter, unsigned i, qf_pose *out,
                      uint32_t *units)
{
    const qf_sample *in = &qfp_input[i];
    qf_fx_sample s;
    if (qf_fx_sample_from_float(in, &s) != QF_OK) {
        *units = QFP_UNTIMED;
        return qf_fx_chain_step_float(ch, in, out);
    }
    qf_fx_pose o;
    const uint32_t t0 = qfp_counter_now(counter);
    const qf_status st = qf_fx_chain_step(ch, &s, &o);
    const uint32_t t1 = qfp_counter_now(counter);
    *units = qfp_counter_to_units(counter, t0, t1);
    qf_fx_pose_to_float(&o, out);
    return st;
}

size_t qfp_fx_ram(const qf_config *cfg)
{
    size_t n = 0;
    switch (cfg->family) {
    case QF_FILTER_NONE:
        n = sizeof(qf_fx_none);
        break;
    case QF_FILTER_SPFIR:
        n = sizeof(qf_fx_spfir);
        break;
    case QF_FILTER_EPFIR:
        n = sizeof(qf_fx_epfir);
        break;
    case QF_FILTER_DES:
        n = sizeof(qf_fx_des);
        break;
    case QF_FILTER_KALMAN:
        n = sizeof(qf_fx_kalman);
        break;
    case QF_FILTER_ONEEURO:
        n = sizeof(qf_fx_oneeuro);
        break;
    case QF_FILTER_ADAPTIVE:
        n = sizeof(qf_fx_adaptive);
        break;
    default:
        break;
    }
    return n + (cfg->predict ? sizeof(qf_fx_predict) : 0u);
}
