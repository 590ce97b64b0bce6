/* SPDX-License-Identifier: MIT */
/*
 * Internal: inlined quaternion kernels shared by quat.c and every filter, so
 * a filter step costs no call overhead. Not installed; the public API is
 * qfilter/quat.h. All functions are total: finite input gives finite output.
 */
#ifndef QFILTER_QUAT_INLINE_H
#define QFILTER_QUAT_INLINE_H

#include <math.h>
#include <stdint.h>

#include "qfilter/quat.h"

#define QFI_PI      3.14159265358979323846f
#define QFI_HALF_PI 1.57079632679489662f
/* pi/2 - (float)(pi/2): the rounding error of QFI_HALF_PI */
#define QFI_HALF_PI_LO (-4.37113883e-8f)

static inline qf_quat qfi_quat(float w, float x, float y, float z)
{
    qf_quat q;
    q.w = w;
    q.x = x;
    q.y = y;
    q.z = z;
    return q;
}

static inline qf_vec3 qfi_vec3(float x, float y, float z)
{
    qf_vec3 v;
    v.x = x;
    v.y = y;
    v.z = z;
    return v;
}

static inline float qfi_dot(qf_quat a, qf_quat b)
{
    return a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z;
}

static inline qf_quat qfi_scale(qf_quat q, float s)
{
    return qfi_quat(q.w * s, q.x * s, q.y * s, q.z * s);
}

static inline qf_quat qfi_conj(qf_quat q) { return qfi_quat(q.w, -q.x, -q.y, -q.z); }

static inline qf_quat qfi_mul(qf_quat a, qf_quat b)
{
    return qfi_quat(a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
                    a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
                    a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
                    a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w);
}

/* conj(a) * b without forming the conjugate */
static inline qf_quat qfi_between(qf_quat a, qf_quat b)
{
    return qfi_quat(a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z,
                    a.w * b.x - a.x * b.w - a.y * b.z + a.z * b.y,
                    a.w * b.y + a.x * b.z - a.y * b.w - a.z * b.x,
                    a.w * b.z - a.x * b.y + a.y * b.x - a.z * b.w);
}

static inline qf_vec3 qfi_v3_scale(qf_vec3 v, float s)
{
    return qfi_vec3(v.x * s, v.y * s, v.z * s);
}
static inline qf_vec3 qfi_v3_add(qf_vec3 a, qf_vec3 b)
{
    return qfi_vec3(a.x + b.x, a.y + b.y, a.z + b.z);
}
static inline qf_vec3 qfi_v3_sub(qf_vec3 a, qf_vec3 b)
{
    return qfi_vec3(a.x - b.x, a.y - b.y, a.z - b.z);
}
/* a + s*b */
static inline qf_vec3 qfi_v3_madd(qf_vec3 a, float s, qf_vec3 b)
{
    return qfi_vec3(a.x + s * b.x, a.y + s * b.y, a.z + s * b.z);
}
static inline float qfi_v3_dot(qf_vec3 a, qf_vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

/* Unit-length scaling for a quaternion known to be finite and not tiny
 * (filters call it on renormalisation of well-conditioned sums). */
static inline qf_quat qfi_normalize_fast(qf_quat q)
{
    return qfi_scale(q, 1.0f / sqrtf(qfi_dot(q, q)));
}

/*
 * Fast transcendental kernels. No libm call (sqrtf is one instruction on
 * x86 and on a Cortex-M4F), no data-dependent loop: each is a fixed
 * sequence of arithmetic and a few branches, so the cost is bounded and
 * the same on both.
 * Polynomials are minimax fits (relative error of the whole expression,
 * Lawson iterations on 4000 Chebyshev points); the error bounds quoted are
 * those of the polynomial, float rounding adds about one ulp. Measured
 * end-to-end errors against SciPy are listed at the top of quat.c.
 */

/* atan(t)/t = 1 + z (A1 + z (A2 + z (A3 + z A4))), z = t^2, for
 * 0 <= t <= tan(pi/8): relative error 2.1e-8 (same degree as Cephes atanf).
 * The factor 2 of the half-angle doubling below is folded in. */
#define QFI_ATAN_A1 (-0.3333295f)
#define QFI_ATAN_A2 0.1997771f
#define QFI_ATAN_A3 (-0.13877675f)
#define QFI_ATAN_A4 0.080537125f

/* 2 atan(t)/t for z = t^2 <= tan^2(pi/8) */
static inline float qfi_atan2x_ratio(float z)
{
    return 2.0f +
           z * (2.0f * QFI_ATAN_A1 +
                z * (2.0f * QFI_ATAN_A2 + z * (2.0f * QFI_ATAN_A3 + z * (2.0f * QFI_ATAN_A4))));
}

/* atan2(y, x) for y, x >= 0, in [0, pi/2]. Octant reduction (the smaller
 * over the larger argument) then the half-angle identity
 * atan(u) = 2 atan(u / (1 + sqrt(1 + u^2))) bring the polynomial's argument
 * into [0, tan(pi/8)]. Homogeneous in (y, x): no overflow for |(y,x)| below
 * ~1e19; (0, 0) gives 0. */
static inline float qfi_atan2_pos(float y, float x)
{
    float lo = y < x ? y : x, hi = y < x ? x : y;
    float t = lo / (hi + sqrtf(y * y + x * x) + 1e-37f);
    float h = t * qfi_atan2x_ratio(t * t);
    return y > x ? (QFI_HALF_PI - h) + QFI_HALF_PI_LO : h;
}

/* Out-of-line slow path of qfi_exp, defined once in quat.c: rare and long,
 * so every inlined caller only carries the fast path and a call.
 * qfi_exp for |v|^2 = a2 > (pi/4)^2 (or NaN): returns cos |v| and stores
 * sin |v| / |v|, the factor of v. */
float qfi_exp_wide(qf_vec3 v, float a2, float *sinc_out);

/* Half-angle log of a unit quaternion, the inverse of the exponential map
 * (thesis eq. 2.15), for the shortest rotation (q with w < 0 is taken as
 * -q), |result| <= pi/2. With h = atan2(|v|, |w|) the half angle,
 * the result is v h/|v|. The common case h <= pi/4 uses
 * tan(h/2) = |v| / (|w| + |q|), so h/|v| = 2 atan(t)/t / (|w| + |q|) needs
 * neither |v| nor a division by it: exact zero and denormal vector parts
 * give v itself (log q ~ v for tiny angles), never 0/0. The result is
 * invariant under scaling of q (|q| between ~1e-19 and ~1e19); any finite
 * input gives a finite output. */
static inline qf_vec3 qfi_log(qf_quat q)
{
    float s2 = q.x * q.x + q.y * q.y + q.z * q.z;
    float w2 = q.w * q.w;
    float n = sqrtf(s2 + w2);
    float k;
    if (s2 < w2) {
        /* 1/(w + sign(w)|q|) carries the sign of w: that is the -q of w < 0 */
        float inv = 1.0f / (q.w + copysignf(n, q.w));
        k = inv * qfi_atan2x_ratio(s2 * inv * inv);
    } else {
        /* h > pi/4 (rare in filters): h = pi/2 - atan(|w|/|v|). The guards
         * keep the zero quaternion and underflowed inputs finite. */
        float s = sqrtf(s2);
        float t = fabsf(q.w) / (s + n + 1e-37f);
        t = t < 1.0f ? t : 1.0f;
        float h = (QFI_HALF_PI - t * qfi_atan2x_ratio(t * t)) + QFI_HALF_PI_LO;
        k = h / (s + 1e-37f);
        k = q.w < 0.0f ? -k : k; /* not copysign: w = -0 keeps +v */
    }
    return qfi_vec3(q.x * k, q.y * k, q.z * k);
}

/* cos r = 1 + z (C1 + z (C2 + z C3)), z = r^2, |r| <= pi/4: error 3.8e-8 */
#define QFI_COS_C1 (-0.49999884f)
#define QFI_COS_C2 0.041655775f
#define QFI_COS_C3 (-0.0013591852f)
/* sin r / r = 1 + z (S1 + z (S2 + z S3)), |r| <= pi/4: error 3.8e-9 */
#define QFI_SINC_S1 (-0.16666655f)
#define QFI_SINC_S2 0.00833216f
#define QFI_SINC_S3 (-0.00019515282f)

static inline float qfi_cos_poly(float z)
{
    return 1.0f + z * (QFI_COS_C1 + z * (QFI_COS_C2 + z * QFI_COS_C3));
}

static inline float qfi_sinc_poly(float z)
{
    return 1.0f + z * (QFI_SINC_S1 + z * (QFI_SINC_S2 + z * QFI_SINC_S3));
}

/* Exponential of a half-angle vector (thesis eq. 2.15 with w = 0):
 * (cos|v|, sin|v| v/|v|). Any finite v
 * gives a finite unit quaternion; |v| <= pi/4 (the common case) costs two
 * short polynomials in |v|^2 and no sqrt or division, and a vector whose
 * square underflows gives (1, v) exactly. */
static inline qf_quat qfi_exp(qf_vec3 v)
{
    float a2 = qfi_v3_dot(v, v);
    float c, k;
    if (a2 <= (QFI_PI * QFI_PI / 16.0f)) {
        c = qfi_cos_poly(a2);
        k = qfi_sinc_poly(a2);
    } else {
        c = qfi_exp_wide(v, a2, &k);
    }
    return qfi_quat(c, v.x * k, v.y * k, v.z * k);
}

/* Slerp along the shortest arc (thesis eq. 1.1), any real t:
 * a exp(t log(a^-1 b)), then
 * renormalised so repeated use (1-euro, SDES) does not drift off unit
 * length. t = 1 gives whichever of b, -b is nearer a. */
static inline qf_quat qfi_slerp(qf_quat a, qf_quat b, float t)
{
    qf_quat d = qfi_exp(qfi_v3_scale(qfi_log(qfi_between(a, b)), t));
    return qfi_normalize_fast(qfi_mul(a, d));
}

/* Rotation angle between a and b in [0, pi], q ~ -q: 2 atan2(|vec|, |w|)
 * of a^-1 b, accurate for tiny angles (no acos). */
static inline float qfi_angle(qf_quat a, qf_quat b)
{
    qf_quat d = qfi_between(a, b);
    return 2.0f * qfi_atan2_pos(sqrtf(d.x * d.x + d.y * d.y + d.z * d.z), fabsf(d.w));
}

/* Sign continuity (thesis §3.2): the representative of q nearer prev. */
static inline qf_quat qfi_continuous(qf_quat prev, qf_quat q)
{
    return qfi_dot(prev, q) < 0.0f ? qfi_scale(q, -1.0f) : q;
}

/* q (0, v) q^-1 for a unit q (thesis §2.3), expanded to
 * v + w t + u x t with t = 2 u x v: 18 multiplications instead of two
 * quaternion products. */
static inline qf_vec3 qfi_rotate(qf_quat q, qf_vec3 v)
{
    qf_vec3 t = qfi_vec3(2.0f * (q.y * v.z - q.z * v.y), 2.0f * (q.z * v.x - q.x * v.z),
                         2.0f * (q.x * v.y - q.y * v.x));
    return qfi_vec3(v.x + q.w * t.x + (q.y * t.z - q.z * t.y),
                    v.y + q.w * t.y + (q.z * t.x - q.x * t.z),
                    v.z + q.w * t.z + (q.x * t.y - q.y * t.x));
}

#endif
