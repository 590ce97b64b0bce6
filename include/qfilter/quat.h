/* SPDX-License-Identifier: MIT */
/*
 * Unit-quaternion maths. Conventions: see qfilter/types.h (scalar-first,
 * Hamilton product, half-angle log, radians).
 *
 * log/exp/slerp use bounded polynomial approximations (no libm
 * transcendental calls, no data-dependent loops); their maximum errors,
 * measured against SciPy at >= 10^6 points, are documented in quat.c and
 * checked by tests/py/test_quat_oracle.py.
 */
#ifndef QFILTER_QUAT_H
#define QFILTER_QUAT_H

#include "qfilter/types.h"

#ifdef __cplusplus
extern "C" {
#endif

static const qf_quat QF_QUAT_IDENTITY = {1.0f, 0.0f, 0.0f, 0.0f};

/* Hamilton product a*b (apply b first, then a). */
qf_quat qf_quat_mul(qf_quat a, qf_quat b);
/* Conjugate (w, -x, -y, -z): the inverse of a unit quaternion. */
qf_quat qf_quat_conj(qf_quat q);
/* conj(a) * b: the rotation from a to b in a's frame. */
qf_quat qf_quat_between(qf_quat a, qf_quat b);
float qf_quat_dot(qf_quat a, qf_quat b);
float qf_quat_norm(qf_quat q);
/* Scale to unit length. Zero (|q| < 1e-12) gives QF_REJECT_ZERO, NaN/Inf
 * QF_REJECT_NONFINITE; *out is then the identity. */
qf_status qf_quat_normalize(qf_quat q, qf_quat *out);

/* Logarithm of a unit quaternion: the half-angle vector (theta/2)·n of the
 * shortest rotation (q with w < 0 is taken as -q), |result| <= pi/2. Any
 * scale of q gives the log of q/|q|; NaN/Inf or zero gives the zero vector.
 * Tiny vector parts (down to denormals) come out to full relative
 * precision: log q = v there. */
qf_vec3 qf_quat_log(qf_quat q);
/* Exponential of a half-angle vector v: (cos|v|, sin|v| v/|v|), always a
 * finite unit quaternion. Exact modulo 2 pi for |v| < 2^24 (the angle is
 * reduced in double-float); |v| >= 2^24, where consecutive floats are 2 rad
 * apart and the angle carries no information, gives the identity, as does
 * NaN/Inf. A v whose square underflows gives (1, v) exactly. */
qf_quat qf_quat_exp(qf_vec3 v);
/* Spherical interpolation along the shortest arc, t in any real (t outside
 * [0,1] extrapolates). slerp(a,b,t) = a exp(t log(a^-1 b)), renormalised;
 * t = 1 gives whichever of b, -b is nearer a. Inputs are normalised first;
 * an invalid a (NaN/Inf/zero) gives the identity, an invalid b or a
 * non-finite t gives a. */
qf_quat qf_quat_slerp(qf_quat a, qf_quat b, float t);

/* Rotation angle (radians, [0, pi]) between two unit quaternions, q and -q
 * counted as one rotation: 2 atan2(|vec(a^-1 b)|, |w|), relative accuracy
 * 2e-7 down to 1e-18 rad (acos of the dot product would give 0 below
 * ~3e-4 rad). Scale invariant; an invalid input (NaN/Inf/zero) gives pi. */
float qf_quat_angle(qf_quat a, qf_quat b);
/* Sign continuity (thesis §3.2): -q if |q - prev|^2 > 2 (i.e. dot < 0),
 * else q. Same rotation, nearest representative. A NaN/Inf in q gives the
 * identity. */
qf_quat qf_quat_continuous(qf_quat prev, qf_quat q);
/* Rotate a vector: q v q* / |q|^2 (so any scale of q works). An invalid q
 * (NaN/Inf/zero) leaves v unchanged; a NaN/Inf in v gives the zero
 * vector. */
qf_vec3 qf_quat_rotate(qf_quat q, qf_vec3 v);

/* Rotation matrix -> unit quaternion with w >= 0. m points at the first
 * element of a row-major 3x3 block whose rows are row_stride floats apart:
 * 3 for a 3x3 matrix, 4 for the top-left block of a row-major 3x4 or 4x4
 * homogeneous matrix. Robust for every rotation including 180 degrees
 * (Shepperd's largest-pivot method). NaN/Inf gives QF_REJECT_NONFINITE; a
 * matrix that is not close to a rotation (columns off unit length or
 * orthogonality by more than 1e-2, or det < 0) gives QF_REJECT_NONUNIT;
 * *out is then the identity. NULL m/out: QF_ERR_NULL; row_stride other than
 * 3 or 4: QF_ERR_PARAM. A uniformly scaled rotation s R (within the
 * tolerance) gives exactly the quaternion of R. */
qf_status qf_quat_from_matrix(const float *m, int row_stride, qf_quat *out);
/* Unit quaternion -> row-major 3x3 rotation matrix m[9] (the matrix of
 * q/|q| for any scale; NaN/Inf or zero q gives the identity matrix). */
void qf_quat_to_matrix(qf_quat q, float m[9]);

#ifdef __cplusplus
}
#endif
#endif
