/* SPDX-License-Identifier: MIT */
/*
 * qfilter fixed point: the number formats, conversions and quaternion
 * functions of the integer-only build for cores without an FPU (Cortex-M0+,
 * M3). The filters of this build have the names qf_fx_<family>_* and follow
 * docs/filters.md exactly as the float build does; only the arithmetic
 * differs (docs/fixed-point.md: formats, error bounds, measured deviation).
 *
 * Formats (QI.F: I integer bits besides the sign, F fractional bits, int32):
 *   qf_fx_quat  components Q1.30: 1.0 = 2^30. Q1.30 and not Q31 because a
 *               unit quaternion has components of exactly +-1 (the identity)
 *               and the guard admits |q| up to 1 + unit_tolerance; Q1.30
 *               holds [-2, 2) with a resolution of 9.3e-10.
 *   qf_fx_vec3  tangent vectors (half-angle log, rad) Q3.28: the whole range
 *               of a half angle (|v| <= pi/2 for the short log, up to pi for
 *               displacements summed by a kernel) fits in [-8, 8), at 3.7e-9
 *               rad resolution.
 *   qf_fx_pos   positions Q11.20 metres: [-2048, 2048) m at 0.95 um.
 *   gains, taps, weights: Q1.30 (their magnitudes stay <= 2 by construction,
 *               checked at init); horizons tau Q7.24 ([0, 64] samples).
 * Intermediates are int64, or int32 with a proven bound. The filter step's
 * kernels use products built for ARMv6-M (Cortex-M0/M0+: MULS only), three
 * 16 x 16 MULS per Q1.30 product with an error of a few 2^-30, the same
 * integer formula on every target (bit-identical outputs everywhere);
 * exact 64-bit products where exactness or range matters (guard
 * decisions, positions, these public functions' products). Where a
 * result can leave its format (positions far out, a Kalman state
 * overshooting) it saturates instead of wrapping; docs/fixed-point.md lists
 * where and what the filters do then.
 *
 * Wire format: the trackers' integer quaternions are either int16
 * components scaled by 2^14 (Q1.14, the common 8-byte packet) or int32
 * scaled by 2^30 (Q1.30, identical to qf_fx_quat); both are exact in Q1.30.
 *
 * Functions of this header take and return unit quaternions in Q1.30 unless
 * said otherwise and never fail on any int32 input: out-of-range values
 * saturate. Error bounds, measured over the whole range against double
 * precision by tests/c/test_fx_quat.c: mul, between <= 2 ulp per component;
 * normalise <= 4 ulp; log <= 2e-8 rad (input rounding included; measured
 * 1.5e-8); exp <= 4e-9 per component for |v| <= pi/2, <= 8e-9 up to pi and
 * <= 2e-8 beyond; exp_scaled <= 1e-8 x max(1, tau |v|) (the angle reduction
 * modulo pi/2 is int64).
 */
#ifndef QFILTER_FX_H
#define QFILTER_FX_H

#include <stdint.h>

#include "qfilter/types.h"

#ifdef __cplusplus
extern "C" {
#endif

#define QF_FX_ONE        (1 << 30) /* 1.0 in Q1.30 */
#define QF_FX_VEC_ONE    (1 << 28) /* 1.0 rad in Q3.28 */
#define QF_FX_POS_ONE    (1 << 20) /* 1.0 m in Q11.20 */
#define QF_FX_TAU_ONE    (1 << 24) /* one sample in Q7.24 */
#define QF_FX_POS_MAX_M  2048.0f   /* |position| below this is representable */
#define QF_FX_WIRE16_ONE (1 << 14) /* wire int16 scale */

typedef struct qf_fx_quat {
    int32_t w, x, y, z; /* Q1.30 */
} qf_fx_quat;

typedef struct qf_fx_vec3 {
    int32_t x, y, z; /* Q3.28 rad (tangent vectors) */
} qf_fx_vec3;

typedef struct qf_fx_pos {
    int32_t x, y, z; /* Q11.20 m */
} qf_fx_pos;

/* One measurement in fixed point; flags as qf_sample (QF_SAMPLE_*). */
typedef struct qf_fx_sample {
    int64_t t_ns;
    qf_fx_quat q; /* need not be exactly unit */
    qf_fx_pos p;  /* used when flags & QF_SAMPLE_POSITION */
    uint32_t flags;
} qf_fx_sample;

/* One output: q unit (|q| within 4 ulp of 1), p saturated to Q11.20. */
typedef struct qf_fx_pose {
    qf_fx_quat q;
    qf_fx_pos p;
} qf_fx_pose;

#define QF_FX_QUAT_IDENTITY ((qf_fx_quat){QF_FX_ONE, 0, 0, 0})

/* ---- conversions -------------------------------------------------------- */
/* Float sample -> fixed point. QF_OK, or the status the float guard would
 * give a sample that has no fixed-point form: QF_REJECT_NONFINITE for NaN or
 * Inf in q (or in p when flagged) and for a position with a component
 * outside +-2048 m (not representable: rejected rather than wrapped or
 * clipped), QF_REJECT_NONUNIT for a quaternion component outside (-2, 2)
 * (its norm is then beyond every admissible unit tolerance). *out is
 * written only on QF_OK. Rounds to nearest. */
qf_status qf_fx_sample_from_float(const qf_sample *in, qf_fx_sample *out);
void qf_fx_pose_to_float(const qf_fx_pose *in, qf_pose *out);
/* Quaternion only: QF_OK, QF_REJECT_NONFINITE, QF_REJECT_NONUNIT as above. */
qf_status qf_fx_quat_from_float(qf_quat q, qf_fx_quat *out);
qf_quat qf_fx_quat_to_float(qf_fx_quat q);
/* Wire formats: int16 components (w, x, y, z) scaled by 2^14, or int32 by
 * 2^30. Exact. */
qf_fx_quat qf_fx_quat_from_wire16(const int16_t wxyz[4]);
qf_fx_quat qf_fx_quat_from_wire32(const int32_t wxyz[4]);
/* Rounded to the nearest wire value, saturated to the int16 range. */
void qf_fx_quat_to_wire16(qf_fx_quat q, int16_t wxyz[4]);
qf_vec3 qf_fx_vec3_to_float(qf_fx_vec3 v);
/* Saturates components beyond the Q3.28 range (|c| >= 8 rad); NaN -> 0. */
qf_fx_vec3 qf_fx_vec3_from_float(qf_vec3 v);

/* ---- quaternion functions (src/fx_quat.c) ------------------------------- */
/* Hamilton product a b. Exact int64 sums, rounded, saturated. */
qf_fx_quat qf_fx_quat_mul(qf_fx_quat a, qf_fx_quat b);
/* a^-1 b for unit a (conj(a) b). */
qf_fx_quat qf_fx_quat_between(qf_fx_quat a, qf_fx_quat b);
/* q / |q| by two Newton steps on 1/sqrt (no division); returns 0 and leaves
 * *out untouched when |q| < 1e-6 (QF_FX_MIN_NORM), else 1. */
int qf_fx_quat_normalise(qf_fx_quat q, qf_fx_quat *out);
/* Half-angle log of the shorter of q, -q (|result| <= pi/2) for unit q:
 * polynomial for asin on a half-angle reduction, division-free. */
qf_fx_vec3 qf_fx_quat_log(qf_fx_quat q);
/* exp(v) for any v (|v| up to 8 sqrt 3 rad): unit quaternion. */
qf_fx_quat qf_fx_quat_exp(qf_fx_vec3 v);
/* exp(tau v), tau Q7.24 in [0, 128): the predictors' extrapolation, whose
 * angle may exceed the Q3.28 range (tau 64 times a 45 degree half angle);
 * reduced modulo pi/2 in int64. Negative tau is taken as 0. */
qf_fx_quat qf_fx_quat_exp_scaled(qf_fx_vec3 v, int32_t tau_q24);

#ifdef __cplusplus
}
#endif
#endif
