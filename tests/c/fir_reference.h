/* SPDX-License-Identifier: MIT */
/* Double-precision reference for the FIR tests, written from the thesis's
 * absolute form (eq. 3.4 and 3.8), not from the b-mask form the library uses:
 *     p_{k+1} = p_k + log(q_k^-1 q_{k+1}),  H = q_c exp(sum_m a_m (p_{c+m} - p_c))
 * over the window padded with the first sample held still (docs/filters.md). */
#ifndef QF_FIR_REFERENCE_H
#define QF_FIR_REFERENCE_H

#include <math.h>

typedef struct ref_quat {
    double w, x, y, z;
} ref_quat;

static inline ref_quat ref_from(qf_quat q)
{
    ref_quat r = {q.w, q.x, q.y, q.z};
    return r;
}

static inline qf_quat ref_to(ref_quat r)
{
    qf_quat q = {(float)r.w, (float)r.x, (float)r.y, (float)r.z};
    return q;
}

static inline ref_quat ref_mul(ref_quat a, ref_quat b)
{
    ref_quat r = {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
                  a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
                  a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
                  a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
    return r;
}

static inline ref_quat ref_conj(ref_quat a)
{
    ref_quat r = {a.w, -a.x, -a.y, -a.z};
    return r;
}

/* half-angle log, shortest arc */
static inline void ref_log(ref_quat q, double v[3])
{
    if (q.w < 0) q.w = -q.w, q.x = -q.x, q.y = -q.y, q.z = -q.z;
    double s = sqrt(q.x * q.x + q.y * q.y + q.z * q.z);
    double k = s > 0 ? atan2(s, q.w) / s : 1.0;
    v[0] = q.x * k, v[1] = q.y * k, v[2] = q.z * k;
}

static inline ref_quat ref_exp(const double v[3])
{
    double a = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    double k = a > 0 ? sin(a) / a : 1.0;
    ref_quat r = {cos(a), v[0] * k, v[1] * k, v[2] * k};
    return r;
}

/* Output of the Lee–Shin filter for centre index c of seq (seq[j] for j < 0
 * is seq[0], the held first sample); a[0..n-1] sums to 1, L past taps. */
static inline ref_quat ref_lee_shin(const ref_quat *seq, int c, const double *a, int n, int past)
{
    double p[64][3];
    ref_quat win[64];
    for (int k = 0; k < n; k++) {
        int j = c - past + k;
        win[k] = seq[j < 0 ? 0 : j];
    }
    p[0][0] = p[0][1] = p[0][2] = 0;
    for (int k = 1; k < n; k++) {
        double w[3];
        ref_log(ref_mul(ref_conj(win[k - 1]), win[k]), w);
        for (int d = 0; d < 3; d++)
            p[k][d] = p[k - 1][d] + w[d];
    }
    double g[3] = {0, 0, 0};
    for (int k = 0; k < n; k++)
        for (int d = 0; d < 3; d++)
            g[d] += a[k] * (p[k][d] - p[past][d]);
    return ref_mul(win[past], ref_exp(g));
}

/* Rotation angle between a and b, insensitive to their norms (acos of a dot
 * product is not: a norm off by 1e-7 reads as 1e-3 rad). */
static inline double ref_angle(ref_quat a, qf_quat b)
{
    ref_quat d = ref_mul(ref_conj(a), ref_from(b));
    double v = sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    return 2.0 * atan2(v, fabs(d.w));
}

#endif
