/* SPDX-License-Identifier: MIT */
/*
 * Fixed-point double exponential smoothing (qfilter/des.h, thesis eq. 4.7,
 * docs/filters.md). S, S' Q1.30 (convex combinations: they stay in range),
 * alpha Q1.30, the trend gains 1 + h k (k = alpha/(1 - alpha), up to 2^30
 * for alpha = 1 - 2^-24 and tau = 64) as int64 Q30, applied split into
 * integer and fraction so that qhat = S + g (S - S') is exact in int64
 * before it is renormalised. rho: Q7.24 (slerp) / Q1.30 (lerp). A position
 * prediction outside Q11.20 restarts the position smoothing on the input,
 * as the float filter does on float overflow. Settings: qf_des_settings.
 */
#ifndef QFILTER_FX_DES_H
#define QFILTER_FX_DES_H

#include "qfilter/des.h"
#include "qfilter/fx_guard.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef qf_des_settings qf_fx_des_settings;
extern const qf_fx_des_settings qf_fx_des_defaults;

typedef struct qf_fx_des {
    qf_fx_guard guard;
    qf_des_settings settings;
    int32_t alpha, beta;                /* alpha and 1 - alpha, Q1.30 */
    int64_t gain_lo, gain_hi, gain_pos; /* 1 + h k, Q30 */
    int32_t rho_q24, rho_q30;           /* tau - floor(tau) */
    int32_t s[4], s2[4];                /* S, S' (w, x, y, z), Q1.30 */
    int32_t sp[3], sp2[3];              /* positions, Q11.20 */
    int pos_started;
    qf_fx_pose last;
} qf_fx_des;

qf_status qf_fx_des_init(qf_fx_des *f, const qf_fx_des_settings *settings);
void qf_fx_des_reset(qf_fx_des *f);
qf_status qf_fx_des_step(qf_fx_des *f, const qf_fx_sample *in, qf_fx_pose *out);
qf_status qf_fx_des_set(qf_fx_des_settings *s, const char *key, const char *value);

#ifdef __cplusplus
}
#endif
#endif
