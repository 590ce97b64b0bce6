/* SPDX-License-Identifier: MIT */
/*
 * FIR kernel helpers (thesis §4.2.2 binomial kernels, §4.3.1 truncated
 * asymmetric kernels, §3.1.3 offset mask). A kernel is written oldest tap
 * first: a[0] is a_{-L}, a[len-1] is a_{R}; R is the number of "future"
 * taps, i.e. the delay of the filter in samples.
 *
 * The FIR families (spfir, epfir) share their settings keys and their
 * validation through qf_kernel_set() and qf_kernel_window().
 */
#ifndef QFILTER_KERNEL_H
#define QFILTER_KERNEL_H

#include "qfilter/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Four floats: the FIR histories keep vectors and quaternions (and taps
 * broadcast to all lanes) in this form so each tap of a weighted sum is one
 * 4-wide multiply-add on SIMD targets. For vectors lane 3 is zero. */
typedef struct qf_lane4 {
    float v[4];
} qf_lane4;

/* Binomial kernel of the given order (order + 1 taps): C(order, k) / 2^order.
 * Needs 0 <= order < cap and order + 1 <= QF_MAX_TAPS, else QF_ERR_PARAM. */
qf_status qf_kernel_binomial(int order, float *a, int cap);

/* First `keep` taps of kernel a[0..len-1], rescaled to sum to 1 (§4.3.1
 * truncation). 1 <= keep <= len <= QF_MAX_TAPS; the kept taps must be finite
 * and must not sum to zero. out may alias a. */
qf_status qf_kernel_truncate(const float *a, int len, int keep, float *out);

/* The thesis's asymmetric binomial kernel (§4.3.1, fig. 4.15): the first
 * k + 1 taps of the binomial kernel of order o = 1.5k, renormalised. k must
 * be even, k >= 2, o + 1 <= QF_MAX_TAPS (so k <= 20) and k + 1 <= cap.
 * The full order-o kernel is centred on its tap L = ceil(o / 2) (for odd o
 * the same rule as the symmetric default of qf_kernel_window), so the
 * truncated kernel has L = ceil(3k / 4) past taps and *future receives
 * R = k - L: k = 4 gives the first 5 taps of (1 6 15 20 15 6 1)/64, i.e.
 * a[-3..1] = (1 6 15 20 15)/57, L = 3, R = 1; k = 2 gives (1 3 3)/7 with
 * L = 2, R = 0; k = 8 gives L = 6, R = 2. */
qf_status qf_kernel_asymmetric_binomial(int k, float *a, int cap, int *future);

/* Resolve FIR settings into a window: validates 1 <= length <= QF_MAX_TAPS,
 * future == -1 or 0 <= future < length, finite taps whose sum is not zero
 * (|sum| > 1e-6 · sum |a|), and writes the kernel scaled to sum to 1 into
 * a[0..length-1], *past = L and *future_taps = R. future == -1 selects the
 * symmetric window R = (length - 1) / 2 rounded down (L = R for odd
 * lengths, L = R + 1 for even ones). QF_ERR_PARAM / QF_ERR_NULL, and then
 * nothing is written. */
qf_status qf_kernel_window(const float *kernel, int length, int future, float *a, int *past,
                           int *future_taps);

/* Offset mask of eq. 3.10 from a normalised kernel a[-L..R] (oldest first):
 * b_m = sum_{j=m+1}^{R} a_j for 0 <= m <= R-1 and b_m = -sum_{j=-L}^{m} a_j
 * for -L <= m <= -1, written oldest first into b[0..L+R-1] (b[0] is b_{-L}).
 * Then q_c exp(sum_m b_m omega_{c+m}) equals eq. 3.8. Needs L, R >= 0 and
 * L + R + 1 <= QF_MAX_TAPS, else QF_ERR_PARAM and b untouched. */
qf_status qf_kernel_offset_mask(const float *a, int past, int future_taps, float *b);

/* The settings keys shared by every FIR family, applied to the family's
 * (kernel, length, future) fields:
 *   kernel=a,b,c,...  taps oldest first (1..QF_MAX_TAPS values); sets the
 *                     length, leaves future as it is;
 *   future=R          future taps / delay (integer; -1: symmetric);
 *   binomial=ORDER    binomial kernel of that order (0..QF_MAX_TAPS-1),
 *                     symmetric (sets future = -1);
 *   asymmetric=K      the §4.3.1 kernel for k = K (see
 *                     qf_kernel_asymmetric_binomial), sets future to its R.
 * Keys apply in order: a later future= overrides. Range checks against the
 * length happen in qf_kernel_window() at init, since keys may come in any
 * order. Unknown keys and malformed values: QF_ERR_PARAM, nothing changed. */
qf_status qf_kernel_set(float *kernel, int *length, int *future, const char *key,
                        const char *value);

#ifdef __cplusplus
}
#endif
#endif
