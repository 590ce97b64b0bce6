/*
 * Lee–Shin tangent-space FIR ("spherical predictive FIR" without the
 * predictor; thesis ch. 3, eq. 3.10–3.12).
 *
 * The kernel a[-L..R] (oldest first, length L+R+1) is scaled to sum to 1
 * and turned into the offset mask b[-L..R-1] at init (eq. 3.10). Each step
 * appends omega_j = log(q_j^-1 q_{j+1}) and emits
 *     H(q_c) = q_c exp( sum_m b_m omega_{c+m} )       (eq. 3.12)
 * for the centre sample c = newest - R: the output lags the input by R
 * samples (R = L is the symmetric filter, R < L the asymmetric kernels of
 * §4.3.1, R = 0 causal). Positions (when present) go through the same
 * kernel a directly.
 *
 * Warm-up: after init or a reset the history is taken as the first sample
 * held still (omega = 0), so the first outputs are well defined; the status
 * is QF_WARMUP until L+R+1 samples were accepted.
 */
#ifndef QFILTER_SPFIR_H
#define QFILTER_SPFIR_H

#include "qfilter/guard.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct qf_spfir_settings {
    int length;                /* taps L+R+1, 1..QF_MAX_TAPS */
    int future;                /* R, 0..length-1; -1: symmetric, (length-1)/2 */
    float kernel[QF_MAX_TAPS]; /* a[-L..R]; any finite values with non-zero sum */
    qf_guard_settings guard;
} qf_spfir_settings;

/* Binomial order 4: (1 4 6 4 1)/16, symmetric, delay 2. */
extern const qf_spfir_settings qf_spfir_defaults;

typedef struct qf_spfir {
    qf_guard guard;
    int L, R;                     /* past and future taps */
    float a[QF_MAX_TAPS];         /* normalised kernel (positions) */
    float b[QF_MAX_TAPS];         /* offset mask b[-L..R-1] (eq. 3.10) */
    qf_vec3 omega[2 * QF_MAX_TAPS]; /* displacement history (implementation-defined layout) */
    qf_quat q[2 * QF_MAX_TAPS];   /* orientation history */
    qf_vec3 p[2 * QF_MAX_TAPS];   /* position history */
    int head;
    int count;                    /* accepted samples since (re)start, saturating */
    qf_pose last;                 /* previous output, repeated on rejection */
} qf_spfir;

qf_status qf_spfir_init(qf_spfir *f, const qf_spfir_settings *settings);
void qf_spfir_reset(qf_spfir *f);
qf_status qf_spfir_step(qf_spfir *f, const qf_sample *in, qf_pose *out);

#ifdef __cplusplus
}
#endif
#endif
