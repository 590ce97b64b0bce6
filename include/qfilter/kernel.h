/*
 * FIR kernel helpers (thesis §4.2.2 binomial kernels, §4.3.1 truncated
 * asymmetric kernels). A kernel is written oldest tap first: a[0] is a_{-L},
 * a[len-1] is a_{R}.
 */
#ifndef QFILTER_KERNEL_H
#define QFILTER_KERNEL_H

#include "qfilter/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Binomial kernel of the given order (order + 1 taps): C(order, k) / 2^order.
 * Needs 0 <= order < cap and order + 1 <= QF_MAX_TAPS, else QF_ERR_PARAM. */
qf_status qf_kernel_binomial(int order, float *a, int cap);

/* First `keep` taps of kernel a[0..len-1], rescaled to sum to 1 (§4.3.1
 * truncation). 1 <= keep <= len; the kept taps must not sum to zero. */
qf_status qf_kernel_truncate(const float *a, int len, int keep, float *out);

/* The thesis's asymmetric binomial kernel: the first k + 1 taps of the
 * binomial kernel of order 1.5k, renormalised (k even, k >= 2). It has
 * L = 3k/4 rounded up past taps... see kernel.c; *future receives R, the
 * number of future taps (the delay in samples). Needs k + 1 <= cap. */
qf_status qf_kernel_asymmetric_binomial(int k, float *a, int cap, int *future);

#ifdef __cplusplus
}
#endif
#endif
