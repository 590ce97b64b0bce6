/* SPDX-License-Identifier: MIT */
/* Internal: 4-lane helpers for the FIR weighted sums (qf_lane4, kernel.h).
 * Written lane by lane so compilers emit one 4-wide multiply-add per tap
 * where SIMD exists, and plain scalar code elsewhere. */
#ifndef QFILTER_LANE4_H
#define QFILTER_LANE4_H

#include "qfilter/kernel.h"
#include "quat_inline.h"

static inline qf_lane4 qfi_lane4(float a, float b, float c, float d)
{
    qf_lane4 l;
    l.v[0] = a;
    l.v[1] = b;
    l.v[2] = c;
    l.v[3] = d;
    return l;
}

static inline qf_lane4 qfi_lane4_vec3(qf_vec3 v) { return qfi_lane4(v.x, v.y, v.z, 0.0f); }
static inline qf_vec3 qfi_vec3_lane4(qf_lane4 l) { return qfi_vec3(l.v[0], l.v[1], l.v[2]); }
static inline qf_lane4 qfi_lane4_quat(qf_quat q) { return qfi_lane4(q.w, q.x, q.y, q.z); }
static inline qf_quat qfi_quat_lane4(qf_lane4 l)
{
    return qfi_quat(l.v[0], l.v[1], l.v[2], l.v[3]);
}

/* Targets with 4-wide float SIMD, where a whole qf_lane4 is one register
 * and one multiply-add per tap. Elsewhere (Cortex-M, soft float) the sums
 * below load each broadcast weight once and skip the lane that is known to
 * be zero: the same operations in the same order on the lanes that matter,
 * so both forms give identical floats. */
#if defined(__SSE__) || defined(__ARM_NEON) || defined(__ALTIVEC__) || defined(__wasm_simd128__)
#define QFI_LANE4_SIMD 1
#else
#define QFI_LANE4_SIMD 0
#endif

#if QFI_LANE4_SIMD
/* sum_k w[k] * x[k] lane by lane, k = 0..n-1 (n <= QF_MAX_TAPS); every
 * w[k] holds one weight in all four lanes */
static inline qf_lane4 qfi_lane4_weighted_sum(const qf_lane4 *w, const qf_lane4 *x, int n)
{
    qf_lane4 acc = qfi_lane4(0.0f, 0.0f, 0.0f, 0.0f);
    for (int k = 0; k < n; k++) {
        acc.v[0] += w[k].v[0] * x[k].v[0];
        acc.v[1] += w[k].v[1] * x[k].v[1];
        acc.v[2] += w[k].v[2] * x[k].v[2];
        acc.v[3] += w[k].v[3] * x[k].v[3];
    }
    return acc;
}

/* The same for vectors (lane 3 of every x[k] zero, so lane 3 of the sum is
 * +0 either way: the 4-wide form adds only +-0 products to +0). */
static inline qf_lane4 qfi_lane4_weighted_sum_vec(const qf_lane4 *w, const qf_lane4 *x, int n)
{
    return qfi_lane4_weighted_sum(w, x, n);
}
#else
/* The scalar sums, written once for `lanes` = 4 (quaternions) and 3
 * (vectors: lane 3 is not summed and stays +0): two taps an iteration
 * (half the loop overhead), added in tap order. A macro that defines each
 * function, so each has its constant lane count (the code of the two
 * functions written out). */
#define QFI_LANE4_SUM_DEFINE(name, lanes)                                                          \
    static inline qf_lane4 name(const qf_lane4 *w, const qf_lane4 *x, int n)                       \
    {                                                                                              \
        float s0 = 0.0f, s1 = 0.0f, s2 = 0.0f, s3 = 0.0f;                                          \
        int k = 0;                                                                                 \
        for (; k + 1 < n; k += 2) {                                                                \
            const float wa = w[k].v[0], wb = w[k + 1].v[0];                                        \
            s0 += wa * x[k].v[0];                                                                  \
            s1 += wa * x[k].v[1];                                                                  \
            s2 += wa * x[k].v[2];                                                                  \
            if ((lanes) == 4) s3 += wa * x[k].v[3];                                                \
            s0 += wb * x[k + 1].v[0];                                                              \
            s1 += wb * x[k + 1].v[1];                                                              \
            s2 += wb * x[k + 1].v[2];                                                              \
            if ((lanes) == 4) s3 += wb * x[k + 1].v[3];                                            \
        }                                                                                          \
        if (k < n) {                                                                               \
            const float wk = w[k].v[0];                                                            \
            s0 += wk * x[k].v[0];                                                                  \
            s1 += wk * x[k].v[1];                                                                  \
            s2 += wk * x[k].v[2];                                                                  \
            if ((lanes) == 4) s3 += wk * x[k].v[3];                                                \
        }                                                                                          \
        return qfi_lane4(s0, s1, s2, s3);                                                          \
    }
/* sum_k w[k] * x[k] lane by lane, k = 0..n-1 (n <= QF_MAX_TAPS); every
 * w[k] holds one weight in all four lanes */
QFI_LANE4_SUM_DEFINE(qfi_lane4_weighted_sum, 4)
/* the same for vectors (lane 3 of every x[k] zero; of the sum, +0) */
QFI_LANE4_SUM_DEFINE(qfi_lane4_weighted_sum_vec, 3)
#endif

#endif
