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

/* sum_k w[k] * x[k] lane by lane, k = 0..n-1 (n <= QF_MAX_TAPS) */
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

#endif
