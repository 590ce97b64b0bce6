/* SPDX-License-Identifier: MIT */
/*
 * Lee–Shin tangent-space FIR ("spherical predictive FIR" without the
 * predictor; thesis ch. 3, eq. 3.10–3.12).
 *
 * The kernel a[-L..R] (oldest first, length n = L+R+1) is scaled to sum to 1
 * and turned into the offset mask b[-L..R-1] at init (eq. 3.10). Each step
 * appends omega_j = log(q_j^-1 q_{j+1}) and emits
 *     H(q_c) = q_c exp( sum_m b_m omega_{c+m} )       (eq. 3.12)
 * for the centre sample c = newest - R: the output lags the input by R
 * samples (R = L is the symmetric filter, R < L the asymmetric kernels of
 * §4.3.1, R = 0 causal). Positions (when present) go through the same
 * kernel a directly: sum_m a_m p_{c+m}.
 *
 * Warm-up: after init or a reset the history is taken as the first sample
 * held still (omega = 0, p = first position), so the first outputs are well
 * defined; the status is QF_WARMUP until n = L+R+1 samples were accepted.
 * The position history starts the same way on the first sample that
 * carries a position.
 *
 * Settings keys (qf_spfir_set, shared with epfir through qf_kernel_set):
 *   kernel=a,b,c,...  taps oldest first, 1..QF_MAX_TAPS of them (sets length)
 *   future=R          future taps = delay in samples; -1: symmetric,
 *                     R = (length-1)/2 rounded down (even lengths: L = R+1)
 *   binomial=ORDER    binomial kernel of that order, symmetric
 *   asymmetric=K      first K+1 taps of the order-1.5K binomial (§4.3.1),
 *                     sets future (K = 4: a[-3..1], R = 1)
 */
#ifndef QFILTER_SPFIR_H
#define QFILTER_SPFIR_H

#include "qfilter/fir.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef qf_fir_settings qf_spfir_settings;

/* Binomial order 4: (1 4 6 4 1)/16, symmetric (future -1), delay 2. */
extern const qf_spfir_settings qf_spfir_defaults;

/*
 * History layout (fir.h): one ring of n slots per signal, every entry
 * written twice. In the omega ring the window's first entry
 * (omega_{newest-n}) is not used by the mask. Only entries written since the
 * last (re)start are read (fir.count says how many).
 */
typedef struct qf_spfir {
    qf_fir_state fir;                /* scalars before the arrays (short load offsets on Thumb-2) */
    qf_quat q_start;                 /* first sample since the (re)start: the virtual history */
    qf_lane4 gain;                   /* last gain sum_m b_m omega_{c+m} (eq. 3.12), lane 3 zero;
                                        kept whole so the sum stays 4-wide */
    qf_lane4 b4[QF_MAX_TAPS];        /* b_m in every lane */
    qf_lane4 a4[QF_MAX_TAPS];        /* a_k in every lane (positions) */
    qf_lane4 omega[2 * QF_MAX_TAPS]; /* displacement ring (x, y, z, 0) */
    qf_quat q[2 * QF_MAX_TAPS];      /* orientation ring */
    qf_lane4 p[2 * QF_MAX_TAPS];     /* position ring (x, y, z, 0) */
    float a[QF_MAX_TAPS];            /* normalised kernel a[-L..R] */
    float b[QF_MAX_TAPS];            /* offset mask b[-L..R-1] (eq. 3.10) */
} qf_spfir;

qf_status qf_spfir_init(qf_spfir *f, const qf_spfir_settings *settings);
void qf_spfir_reset(qf_spfir *f);
qf_status qf_spfir_step(qf_spfir *f, const qf_sample *in, qf_pose *out);
/* Keys above; QF_ERR_PARAM for unknown keys or bad values. */
qf_status qf_spfir_set(qf_spfir_settings *s, const char *key, const char *value);

#ifdef __cplusplus
}
#endif
#endif
