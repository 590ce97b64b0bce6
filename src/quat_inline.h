/*
 * Internal: inlined quaternion kernels shared by quat.c and every filter, so
 * a filter step costs no call overhead. Not installed; the public API is
 * qfilter/quat.h. All functions are total: finite input gives finite output.
 */
#ifndef QFILTER_QUAT_INLINE_H
#define QFILTER_QUAT_INLINE_H

#include <math.h>

#include "qfilter/quat.h"

#define QFI_PI 3.14159265358979323846f
#define QFI_HALF_PI 1.57079632679489662f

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

static inline float qfi_dot(qf_quat a, qf_quat b) { return a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z; }

static inline qf_quat qfi_scale(qf_quat q, float s) { return qfi_quat(q.w * s, q.x * s, q.y * s, q.z * s); }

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

static inline qf_vec3 qfi_v3_scale(qf_vec3 v, float s) { return qfi_vec3(v.x * s, v.y * s, v.z * s); }
static inline qf_vec3 qfi_v3_add(qf_vec3 a, qf_vec3 b) { return qfi_vec3(a.x + b.x, a.y + b.y, a.z + b.z); }
static inline qf_vec3 qfi_v3_sub(qf_vec3 a, qf_vec3 b) { return qfi_vec3(a.x - b.x, a.y - b.y, a.z - b.z); }
/* a + s*b */
static inline qf_vec3 qfi_v3_madd(qf_vec3 a, float s, qf_vec3 b)
{
    return qfi_vec3(a.x + s * b.x, a.y + s * b.y, a.z + s * b.z);
}
static inline float qfi_v3_dot(qf_vec3 a, qf_vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

/* Unit-length scaling for a quaternion known to be finite and not tiny
 * (filters call it on renormalisation of well-conditioned sums). */
static inline qf_quat qfi_normalize_fast(qf_quat q) { return qfi_scale(q, 1.0f / sqrtf(qfi_dot(q, q))); }

/* Half-angle log of a unit quaternion (shortest rotation). */
static inline qf_vec3 qfi_log(qf_quat q)
{
    if (q.w < 0.0f) q = qfi_scale(q, -1.0f);
    float s = sqrtf(q.x * q.x + q.y * q.y + q.z * q.z);
    float k = s > 0.0f ? atan2f(s, q.w) / s : 1.0f / (q.w > 0.0f ? q.w : 1.0f);
    return qfi_vec3(q.x * k, q.y * k, q.z * k);
}

/* Exponential of a half-angle vector. */
static inline qf_quat qfi_exp(qf_vec3 v)
{
    float a = sqrtf(qfi_v3_dot(v, v));
    float k = a > 1e-19f ? sinf(a) / a : 1.0f;
    return qfi_quat(cosf(a), v.x * k, v.y * k, v.z * k);
}

#endif
