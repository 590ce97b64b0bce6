/* SPDX-License-Identifier: MIT */
/*
 * Fixed-point Lee–Shin tangent-space FIR (qfilter/spfir.h, thesis eq.
 * 3.10–3.12; semantics docs/filters.md). Settings and keys are the float
 * family's (qf_spfir_settings, qf_spfir_set); init converts the normalised
 * kernel a to Q1.30 and the offset mask b to Q2.29. Kernels with a tap
 * |a_m| >= 2, a mask entry |b_m| >= 4, sum |a_m| > 3.99 or sum |b_m| > 40
 * are QF_ERR_PARAM: inside these bounds every int64 sum of a step provably
 * fits (|omega_c| <= pi/2 < 2^28.65 in Q3.28, so sum |b_m omega| <
 * 40 x 2^29 x 2^28.65 < 2^63; |p| < 2^31 in Q11.20 and sum |a| < 4 give
 * < 2^63). Every kernel with non-negative taps qualifies: sum |a| = 1 and
 * sum |b| = sum |j| a_j <= max(L, R) <= 32. History: omega Q3.28, q Q1.30,
 * p Q11.20, in rings with every entry written twice as in the float
 * filter.
 */
#ifndef QFILTER_FX_SPFIR_H
#define QFILTER_FX_SPFIR_H

#include "qfilter/fx_fir.h"
#include "qfilter/fx_guard.h"
#include "qfilter/spfir.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef qf_spfir_settings qf_fx_spfir_settings;
extern const qf_fx_spfir_settings qf_fx_spfir_defaults;

typedef struct qf_fx_spfir {
    qf_fx_fir_state fir;
    int32_t a[QF_MAX_TAPS]; /* normalised kernel, Q1.30 */
    int32_t b[QF_MAX_TAPS]; /* offset mask (eq. 3.10), Q2.29 */
    int mask_sum32;         /* sum |b| <= 5: the mask sum fits int32 (set at init) */
    qf_fx_vec3 omega[2 * QF_MAX_TAPS];
    qf_fx_quat q[2 * QF_MAX_TAPS];
    qf_fx_pos p[2 * QF_MAX_TAPS];
} qf_fx_spfir;

qf_status qf_fx_spfir_init(qf_fx_spfir *f, const qf_fx_spfir_settings *settings);
void qf_fx_spfir_reset(qf_fx_spfir *f);
qf_status qf_fx_spfir_step(qf_fx_spfir *f, const qf_fx_sample *in, qf_fx_pose *out);
qf_status qf_fx_spfir_set(qf_fx_spfir_settings *s, const char *key, const char *value);

/* Internal, shared with fx_epfir: the kernel a (and optionally the mask b)
 * of FIR settings in Q1.30 under the bounds above. */
qf_status qfi_fx_fir_kernel(const qf_fir_settings *s, int32_t *a, int32_t *b, int *past,
                            int *future);

#ifdef __cplusplus
}
#endif
#endif
