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
 * shortest rotation (q with w < 0 is taken as -q), |result| <= pi/2. */
qf_vec3 qf_quat_log(qf_quat q);
/* Exponential of a half-angle vector v: (cos|v|, sin|v| v/|v|). Any finite
 * v; |v| below ~1e-19 gives the identity direction exactly. */
qf_quat qf_quat_exp(qf_vec3 v);
/* Spherical interpolation along the shortest arc, t in any real (t outside
 * [0,1] extrapolates). slerp(a,b,t) = a exp(t log(a^-1 b)). */
qf_quat qf_quat_slerp(qf_quat a, qf_quat b, float t);

/* Rotation angle (radians, [0, pi]) between two unit quaternions, q and -q
 * counted as one rotation. */
float qf_quat_angle(qf_quat a, qf_quat b);
/* Sign continuity (thesis §3.2): -q if |q - prev|^2 > 2 (i.e. dot < 0),
 * else q. Same rotation, nearest representative. */
qf_quat qf_quat_continuous(qf_quat prev, qf_quat q);
/* Rotate a vector: q v q*. */
qf_vec3 qf_quat_rotate(qf_quat q, qf_vec3 v);

/* Rotation matrix -> unit quaternion with w >= 0. m points at the first
 * element of a row-major 3x3 block whose rows are row_stride floats apart:
 * 3 for a 3x3 matrix, 4 for the top-left block of a row-major 3x4 or 4x4
 * homogeneous matrix. Robust for every rotation including 180 degrees
 * (Shepperd's largest-pivot method). NaN/Inf gives QF_REJECT_NONFINITE; a
 * matrix that is not close to a rotation (columns off unit length or
 * orthogonality by more than 1e-2, or det < 0) gives QF_REJECT_NONUNIT. */
qf_status qf_quat_from_matrix(const float *m, int row_stride, qf_quat *out);
/* Unit quaternion -> row-major 3x3 rotation matrix m[9]. */
void qf_quat_to_matrix(qf_quat q, float m[9]);

#ifdef __cplusplus
}
#endif
#endif
