/* SPDX-License-Identifier: MIT */
/*
 * Fixed-point velocity-extrapolation predictor (qfilter/predict.h, thesis
 * §4.3.2): displacements v_j = log(f_{j-1}^-1 f_j) in Q3.28, weights Q1.30,
 * tau Q7.24, output f_i exp(tau vbar) by qf_fx_quat_exp_scaled (the angle
 * tau |vbar| may reach 64 x pi/2: reduced in int64), positions
 * f_p + tau dbar saturated to Q11.20. Settings: qf_predict_settings.
 */
#ifndef QFILTER_FX_PREDICT_H
#define QFILTER_FX_PREDICT_H

#include "qfilter/fx.h"
#include "qfilter/predict.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef qf_predict_settings qf_fx_predict_settings;

typedef struct qf_fx_predict {
    qf_predict_settings settings;
    int32_t tau_q24;
    int32_t w[QF_MAX_TRACE]; /* weights, oldest first, Q1.30 */
    int w16;                 /* every weight has zero low 16 bits (2-MULS position sums) */
    qf_fx_vec3 v[2 * QF_MAX_TRACE];
    qf_fx_pos dp[2 * QF_MAX_TRACE];
    int head, count, started;
    qf_fx_quat q_last;
    qf_fx_pos p_last;
    qf_fx_vec3 vbar;
    qf_fx_pos dbar;
    qf_fx_pose last;
} qf_fx_predict;

qf_status qf_fx_predict_init(qf_fx_predict *p, const qf_fx_predict_settings *settings);
void qf_fx_predict_reset(qf_fx_predict *p);
qf_status qf_fx_predict_step(qf_fx_predict *p, qf_status upstream, const qf_fx_pose *in,
                             qf_fx_pose *out);

#ifdef __cplusplus
}
#endif
#endif
