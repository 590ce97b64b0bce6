/*
 * Euclidean FIR on quaternion components with renormalisation ("EPFIR",
 * thesis §5.2.5): q_out = normalise( sum_m a_m q_{c+m} ) over sign-aligned
 * inputs, c = newest - R. Same kernel convention, delay, warm-up and
 * position handling as qf_spfir (see spfir.h). If the weighted sum is
 * degenerate (|sum| < 1e-6, quaternions spread over the sphere) the centre
 * sample is emitted instead.
 */
#ifndef QFILTER_EPFIR_H
#define QFILTER_EPFIR_H

#include "qfilter/guard.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct qf_epfir_settings {
    int length;                /* taps L+R+1, 1..QF_MAX_TAPS */
    int future;                /* R, 0..length-1; -1: symmetric */
    float kernel[QF_MAX_TAPS]; /* a[-L..R], oldest first, non-zero sum */
    qf_guard_settings guard;
} qf_epfir_settings;

/* Binomial order 4, symmetric, delay 2. */
extern const qf_epfir_settings qf_epfir_defaults;

typedef struct qf_epfir {
    qf_guard guard;
    int L, R;
    float a[QF_MAX_TAPS];
    qf_quat q[2 * QF_MAX_TAPS]; /* implementation-defined layout */
    qf_vec3 p[2 * QF_MAX_TAPS];
    int head;
    int count;
    qf_pose last;
} qf_epfir;

qf_status qf_epfir_init(qf_epfir *f, const qf_epfir_settings *settings);
void qf_epfir_reset(qf_epfir *f);
qf_status qf_epfir_step(qf_epfir *f, const qf_sample *in, qf_pose *out);

#ifdef __cplusplus
}
#endif
#endif
