/* SPDX-License-Identifier: MIT */
/*
 * What the two FIR families (spfir: Lee–Shin tangent-space FIR, §3.1;
 * epfir: Euclidean FIR with renormalisation, §3.3) share, in both number
 * types: one settings struct (the kernel window and the guard, keys of
 * qf_kernel_set) and the scaffold state of the float filters (the window's
 * bookkeeping and the previous output, src/fir_scaffold.h).
 */
#ifndef QFILTER_FIR_H
#define QFILTER_FIR_H

#include "qfilter/guard.h"
#include "qfilter/kernel.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct qf_fir_settings {
    int length;                /* taps L+R+1, 1..QF_MAX_TAPS */
    int future;                /* R, 0..length-1; -1: symmetric, (length-1)/2 */
    float kernel[QF_MAX_TAPS]; /* a[-L..R], oldest first; any finite values with non-zero sum */
    qf_guard_settings guard;
} qf_fir_settings;

/* Binomial order 4: (1 4 6 4 1)/16, symmetric (future -1), delay 2: the
 * default of every FIR family. */
#define QF_FIR_DEFAULTS_INIT                                                                       \
    {                                                                                              \
        5, -1, {1.0f / 16, 4.0f / 16, 6.0f / 16, 4.0f / 16, 1.0f / 16}, QF_GUARD_DEFAULTS_INIT     \
    }

/* One "key=value" setting of any FIR family (keys of qf_kernel_set: kernel,
 * future, binomial, ...): QF_OK, QF_ERR_NULL, or QF_ERR_PARAM with *s
 * unchanged. qf_spfir_set, qf_epfir_set and their fixed-point twins are this. */
qf_status qf_fir_set(qf_fir_settings *s, const char *key, const char *value);

/* The window's bookkeeping. The histories are rings of n slots with every
 * entry written twice (slot h and h + n), so the window oldest..newest is
 * always the contiguous run [h+1, h+n]: no modulo, no shifting. */
typedef struct qf_fir_state {
    qf_guard guard;
    int past, future;     /* L and R */
    int n;                /* L + R + 1 */
    int head;             /* newest entry at head and head + n */
    int count;            /* accepted samples since (re)start, saturates at n */
    int position_started; /* the position history holds real data */
    qf_lane4 p_sum;       /* last sum_m a_m p_{c+m}, lane 3 zero: kept whole (a store) so
                             the compiler keeps the sum 4-wide */
    qf_pose last;         /* previous output, repeated on rejection */
} qf_fir_state;

#ifdef __cplusplus
}
#endif
#endif
