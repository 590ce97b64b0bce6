/* SPDX-License-Identifier: MIT */
/*
 * Euclidean FIR on quaternion components with renormalisation ("EPFIR",
 * thesis §3.3, §5.2.5): q_out = normalise( sum_m a_m q_{c+m} ) over
 * sign-aligned inputs, c = newest - R. Same kernel convention, settings
 * keys (kernel=, future=, binomial=, asymmetric=; see spfir.h and
 * qf_kernel_set), delay, warm-up and position handling as qf_spfir. If the
 * weighted sum is degenerate (|sum| < 1e-6, quaternions spread over the
 * sphere, §3.3) the centre sample q_c is emitted instead.
 */
#ifndef QFILTER_EPFIR_H
#define QFILTER_EPFIR_H

#include "qfilter/fir.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef qf_fir_settings qf_epfir_settings;

/* Binomial order 4: (1 4 6 4 1)/16, symmetric (future -1), delay 2. */
extern const qf_epfir_settings qf_epfir_defaults;

/* History: rings of n slots with every entry written twice (fir.h). */
typedef struct qf_epfir {
    qf_fir_state fir;            /* scalars before the arrays (short load offsets on Thumb-2) */
    qf_lane4 a4[QF_MAX_TAPS];    /* a_k in every lane */
    qf_lane4 q[2 * QF_MAX_TAPS]; /* sign-aligned orientation ring (w, x, y, z) */
    qf_lane4 p[2 * QF_MAX_TAPS]; /* position ring (x, y, z, 0) */
    float a[QF_MAX_TAPS];        /* normalised kernel a[-L..R] */
} qf_epfir;

qf_status qf_epfir_init(qf_epfir *f, const qf_epfir_settings *settings);
void qf_epfir_reset(qf_epfir *f);
qf_status qf_epfir_step(qf_epfir *f, const qf_sample *in, qf_pose *out);
/* Keys of qf_kernel_set; QF_ERR_PARAM for unknown keys or bad values. */
qf_status qf_epfir_set(qf_epfir_settings *s, const char *key, const char *value);

#ifdef __cplusplus
}
#endif
#endif
