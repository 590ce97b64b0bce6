/* SPDX-License-Identifier: MIT */
/*
 * Fixed-point Euclidean FIR (qfilter/epfir.h): normalise(sum a_m q_{c+m})
 * over sign-aligned Q1.30 inputs, the sum in int64 (Q60); the centre sample
 * when |sum| < 1e-6. Settings and keys are the float family's; kernel
 * bounds as qfilter/fx_spfir.h (|a_m| < 2, sum |a_m| <= 3.99).
 */
#ifndef QFILTER_FX_EPFIR_H
#define QFILTER_FX_EPFIR_H

#include "qfilter/epfir.h"
#include "qfilter/fx_fir.h"
#include "qfilter/fx_guard.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef qf_epfir_settings qf_fx_epfir_settings;
extern const qf_fx_epfir_settings qf_fx_epfir_defaults;

typedef struct qf_fx_epfir {
    qf_fx_fir_state fir;
    int32_t a[QF_MAX_TAPS]; /* Q1.30 */
    qf_fx_quat q[2 * QF_MAX_TAPS];
    qf_fx_pos p[2 * QF_MAX_TAPS];
} qf_fx_epfir;

qf_status qf_fx_epfir_init(qf_fx_epfir *f, const qf_fx_epfir_settings *settings);
void qf_fx_epfir_reset(qf_fx_epfir *f);
qf_status qf_fx_epfir_step(qf_fx_epfir *f, const qf_fx_sample *in, qf_fx_pose *out);
qf_status qf_fx_epfir_set(qf_fx_epfir_settings *s, const char *key, const char *value);

#ifdef __cplusplus
}
#endif
#endif
