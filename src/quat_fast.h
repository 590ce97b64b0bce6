/* SPDX-License-Identifier: MIT */
/*
 * Internal: fast paths of qfi_log / qfi_exp for the small rotations a
 * per-sample filter sees (consecutive samples, filter gains, predictor
 * steps). Inside the range they are polynomials in the squared norm (no
 * sqrt, no libm call) accurate to float rounding; outside it (or for
 * non-finite input) they return qfi_log / qfi_exp exactly, so they are total
 * and agree with the reference kernels everywhere to ~1e-7.
 */
#ifndef QFILTER_QUAT_FAST_H
#define QFILTER_QUAT_FAST_H

#include "quat_inline.h"

/* |v|^2 bound of the fast paths: half-angle 0.2 rad, a 22.9 degree rotation */
#define QFI_SMALL_SQ 0.04f

/* Half-angle log of a unit quaternion. For w > 0 and s = |(x,y,z)| < 0.2,
 * atan2(s, w) / s = asin(s) / s = 1 + s^2/6 + 3 s^4/40 + 5 s^6/112
 * + 35 s^8/1152 + O(s^10) (next term < 3e-9 relative). */
static inline qf_vec3 qfi_log_small(qf_quat q)
{
    float s2 = q.x * q.x + q.y * q.y + q.z * q.z;
    if (!(s2 < QFI_SMALL_SQ && q.w > 0.0f)) return qfi_log(q);
    float k = 1.0f + s2 * (1.0f / 6.0f +
                           s2 * (3.0f / 40.0f + s2 * (5.0f / 112.0f + s2 * (35.0f / 1152.0f))));
    return qfi_vec3(q.x * k, q.y * k, q.z * k);
}

/* Exponential of a half-angle vector v, a = |v| < 0.2:
 * cos a = 1 - a^2/2 + a^4/24 - a^6/720 (+ < 7e-11),
 * sin(a)/a = 1 - a^2/6 + a^4/120 - a^6/5040 (+ < 8e-12). */
static inline qf_quat qfi_exp_small(qf_vec3 v)
{
    float a2 = qfi_v3_dot(v, v);
    if (!(a2 < QFI_SMALL_SQ)) return qfi_exp(v);
    float c = 1.0f - a2 * (0.5f - a2 * (1.0f / 24.0f - a2 * (1.0f / 720.0f)));
    float k = 1.0f - a2 * (1.0f / 6.0f - a2 * (1.0f / 120.0f - a2 * (1.0f / 5040.0f)));
    return qfi_quat(c, v.x * k, v.y * k, v.z * k);
}

#endif
