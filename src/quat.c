/* SPDX-License-Identifier: MIT */
/*
 * Public quaternion API: exported wrappers around the inlined kernels of
 * quat_inline.h (filters use those directly), plus the matrix conversions.
 * The wrappers add what a library boundary needs: validation of arbitrary
 * input (NaN/Inf, zero, any scale) so no output is ever NaN.
 *
 * Measured accuracy (tests/py/test_quat_oracle.py, `pytest -s` prints it):
 * max abs error against SciPy Rotation in float64 on the same float32
 * inputs, 10^6 random + edge-case points each (tiny angles down to
 * denormals, w ~ 0, 180-degree axes, |v| up to 1.6e7, t in [-1, 2]):
 *   log                         3.1e-7 rad  (worst near half angle pi/2)
 *   exp                         2.3e-7      (unit-norm error 2.1e-7)
 *   log(exp v) - v, |v| < pi/2  2.4e-7
 *   slerp                       5.0e-7 (1 + |t|) rad of rotation
 *   angle                       5.8e-7 rad; relative 2.0e-7 for 1e-18..1e-3
 *   mul                         1.3e-7
 *   rotate                      5.6e-7 |v|
 *   to_matrix                   4.5e-7
 *   from_matrix                 1.8e-7 (incl. the float32 matrix rounding)
 * tests/c/test_quat.c checks the same bounds against double libm (2e4
 * points per function); a 4e6-point sweep of the kernels against double
 * libm gave log 2.8e-7, exp 2.9e-7 over every |v| < 2^24.
 *
 * Cost, x86-64 instructions per call of the kernel, gcc 12.2 / clang 14
 * -O2, counted with
 *   LD_BIND_NOW=1 valgrind --tool=callgrind --toggle-collect=drv_log ./drv
 * on a driver whose noinline drv_log(const qf_quat *q, qf_vec3 *out)
 * { *out = qfi_log(*q); } (likewise for the others) includes the loads and
 * stores a filter pays, not a by-value struct ABI. Common path (half angle
 * or |v| <= pi/4):
 *   qfi_log    48 / 47   (the arithmetic itself: 33, one sqrtf, one div)
 *   qfi_exp    45 / 36   (arithmetic 25: two degree-3 polynomials)
 *   qfi_slerp 188 / 184  (between, log, exp, mul, renormalise)
 *   qfi_angle  87 / 94
 * Rare paths: log with half angle > pi/4 60 / 60; exp with pi/4 < |v| < 2
 * 73 / 69, with |v| >= 2 225 / 199 (double-float |v| and Cody-Waite
 * reduction). The libm versions they replace (atan2f; sinf + cosf) cost
 * 158 / 169 and 87 / 83. On the Cortex-M firmware (make test-firmware) the
 * kernels also make every target bit-exact with the host build.
 */
#include "qfilter/quat.h"

#include "quat_inline.h"

/* |v| at or above this gives the identity: consecutive floats there are
 * 2 rad apart, so the angle carries no information. */
#define QF_EXP_HUGE 16777216.0f
/* pi/2 = QF_PIO2_1 + QF_PIO2_2 + QF_PIO2_3 (Cody-Waite): the first two
 * have at most 12 significant bits, so their products with 12-bit halves of
 * the quadrant count are exact. */
#define QF_PIO2_1      0x1.92p+0f
#define QF_PIO2_2      0x1.fb4p-12f
#define QF_PIO2_3      0x1.4442d2p-24f
#define QF_TWO_OVER_PI 0.63661975f

/* x^2 = hi + lo exactly (Dekker's split; no FMA needed, exact with one). */
static float square_err(float x, float *hi)
{
    float c = 4097.0f * x, xh = c - (c - x), xl = x - xh;
    *hi = x * x;
    return ((xh * xh - *hi) + 2.0f * xh * xl) + xl * xl;
}

/* a + b = sum + returned error, exactly (Knuth's two-sum). */
static float sum_err(float a, float b, float *sum)
{
    float s = a + b, bb = s - a;
    *sum = s;
    return (a - (s - bb)) + (b - bb);
}

/* qfi_exp for |v| > pi/4 (declared in quat_inline.h). The angle a = |v| is formed in double-float
 * (a_hi + a_lo, ~2^-46 relative): a plain float |v| would be off by up to
 * an ulp of |v|, i.e. whole radians for |v| ~ 1e7. Then a is reduced to
 * r = a - j pi/2 in [-pi/4, pi/4] (j < 2^24, exact-product Cody-Waite
 * steps) and sin/cos are picked by the quadrant j mod 4. Exact modulo 2 pi:
 * exp(v) and exp(v + 2 pi n v/|v|) agree to rounding. Returns cos a and
 * stores sin a / a, the factor of v. */
float qfi_exp_wide(qf_vec3 v, float a2, float *sinc_out)
{
    float a = sqrtf(a2);
    if (a < 2.0f) {
        /* Quadrant 1 only (the half-angle vectors of rotations below 229
         * degrees, which is where slerp, the predictor and the filters'
         * rare large steps land): r = a - pi/2, the first step exact
         * (Sterbenz). Here the float |v| is good enough (its rounding adds
         * < 3e-8 to the error), and this path costs a fifth of the general
         * one on soft-float cores. */
        float r = (a - QF_PIO2_1) - (QF_PIO2_2 + QF_PIO2_3);
        float z = r * r;
        *sinc_out = qfi_cos_poly(z) / a;
        return -r * qfi_sinc_poly(z);
    }
    if (!(a < QF_EXP_HUGE)) { /* also a2 overflowed to inf: the identity */
        *sinc_out = 0.0f;
        return 1.0f;
    }
    float hx, hy, hz, s01, s012;
    float lo = square_err(v.x, &hx) + square_err(v.y, &hy) + square_err(v.z, &hz);
    lo += sum_err(hx, hy, &s01);
    lo += sum_err(s01, hz, &s012);
    float ah2;
    float ah2_lo = square_err(a, &ah2);
    float a_lo = (((s012 - ah2) - ah2_lo) + lo) / (2.0f * a);
    int32_t j = (int32_t)((a + a_lo) * QF_TWO_OVER_PI + 0.5f);
    float jh = (float)(j & ~0xfff), jl = (float)(j & 0xfff);
    float r = a - jh * QF_PIO2_1;
    r -= jl * QF_PIO2_1;
    r -= jh * QF_PIO2_2;
    r -= jl * QF_PIO2_2;
    r -= (float)j * QF_PIO2_3;
    r += a_lo;
    /* j came from a rounded a 2/pi (one ulp is a whole quadrant count near
     * 2^24): two exact steps bring r back into [-pi/4, pi/4] */
    for (int step = 0; step < 2; step++) {
        if (r > 0.25f * QFI_PI) {
            j++;
            r = ((r - QF_PIO2_1) - QF_PIO2_2) - QF_PIO2_3;
        } else if (r < -0.25f * QFI_PI) {
            j--;
            r = ((r + QF_PIO2_1) + QF_PIO2_2) + QF_PIO2_3;
        }
    }
    float z = r * r;
    float c = qfi_cos_poly(z), s = r * qfi_sinc_poly(z);
    float cos_a, sin_a;
    switch (j & 3) {
    case 0:
        cos_a = c, sin_a = s;
        break;
    case 1:
        cos_a = -s, sin_a = c;
        break;
    case 2:
        cos_a = -c, sin_a = -s;
        break;
    default:
        cos_a = s, sin_a = -c;
        break;
    }
    *sinc_out = sin_a / a;
    return cos_a;
}

qf_quat qf_quat_mul(qf_quat a, qf_quat b) { return qfi_mul(a, b); }
qf_quat qf_quat_conj(qf_quat q) { return qfi_conj(q); }
qf_quat qf_quat_between(qf_quat a, qf_quat b) { return qfi_between(a, b); }
float qf_quat_dot(qf_quat a, qf_quat b) { return qfi_dot(a, b); }
float qf_quat_norm(qf_quat q) { return sqrtf(qfi_dot(q, q)); }

static int finite4(qf_quat q)
{
    return isfinite(q.w) && isfinite(q.x) && isfinite(q.y) && isfinite(q.z);
}
static int finite3(qf_vec3 v) { return isfinite(v.x) && isfinite(v.y) && isfinite(v.z); }

static float max2(float a, float b) { return a > b ? a : b; }

/* for finite q (fmaxf would be a libm call for its NaN rules) */
static float max_abs4(qf_quat q)
{
    return max2(max2(fabsf(q.w), fabsf(q.x)), max2(fabsf(q.y), fabsf(q.z)));
}

/* Bring a finite, non-zero q to max |component| = 1 so that the kernels'
 * squares neither overflow nor underflow. 0 for NaN/Inf or zero. */
static int prescale(qf_quat *q)
{
    if (!finite4(*q)) return 0;
    float m = max_abs4(*q);
    if (!(m > 0.0f)) return 0;
    *q = qfi_scale(*q, 1.0f / m);
    return 1;
}

qf_status qf_quat_normalize(qf_quat q, qf_quat *out)
{
    if (!out) return QF_ERR_NULL;
    *out = QF_QUAT_IDENTITY;
    if (!finite4(q)) return QF_REJECT_NONFINITE;
    /* scale first so huge or tiny components neither overflow nor underflow */
    float m = max_abs4(q);
    if (m < 1e-12f) return QF_REJECT_ZERO;
    q = qfi_scale(q, 1.0f / m);
    *out = qfi_scale(q, 1.0f / sqrtf(qfi_dot(q, q)));
    return QF_OK;
}

/* log is invariant under scaling of q, so any finite non-zero q gives the
 * log of q/|q|; NaN/Inf or zero gives the zero vector (identity). */
qf_vec3 qf_quat_log(qf_quat q)
{
    if (!prescale(&q)) return qfi_vec3(0.0f, 0.0f, 0.0f);
    return qfi_log(q);
}

/* NaN/Inf in v gives the identity. */
qf_quat qf_quat_exp(qf_vec3 v)
{
    if (!finite3(v)) return QF_QUAT_IDENTITY;
    return qfi_exp(v);
}

/* Inputs are normalised first. An invalid a (NaN/Inf/zero) gives the
 * identity; an invalid b or a non-finite t gives a. */
qf_quat qf_quat_slerp(qf_quat a, qf_quat b, float t)
{
    qf_quat ua, ub;
    if (qf_quat_normalize(a, &ua) != QF_OK) return QF_QUAT_IDENTITY;
    if (qf_quat_normalize(b, &ub) != QF_OK || !isfinite(t)) return ua;
    return qfi_slerp(ua, ub, t);
}

/* Scale invariant in both arguments; an invalid input (NaN/Inf/zero) gives
 * pi, the largest angle, so a jump check on a corrupted sample fails safe. */
float qf_quat_angle(qf_quat a, qf_quat b)
{
    if (!prescale(&a) || !prescale(&b)) return QFI_PI;
    return qfi_angle(a, b);
}

/* A NaN/Inf in q gives the identity (never a NaN out). */
qf_quat qf_quat_continuous(qf_quat prev, qf_quat q)
{
    if (!finite4(q)) return QF_QUAT_IDENTITY;
    return qfi_continuous(prev, q);
}

/* 2/|q|^2 for a finite q, rescaling it only when |q|^2 would leave the
 * float range (a rescale costs a rounding of every component); 0 for a
 * NaN/Inf or zero q. */
static float two_over_norm2(qf_quat *q)
{
    if (!finite4(*q)) return 0.0f;
    float n2 = qfi_dot(*q, *q);
    if (!(n2 > 1e-30f && n2 < 1e30f)) {
        if (!prescale(q)) return 0.0f;
        n2 = qfi_dot(*q, *q);
    }
    return 2.0f / n2;
}

/* Rotates by q/|q| (any scale) without normalising q first: with
 * s = 2/|q|^2 and t = s (u x v), q v q* / |q|^2 = v + w t + u x t, one
 * rounding fewer than normalising. An invalid q (NaN/Inf/zero) leaves v
 * unchanged, a NaN/Inf in v gives the zero vector. */
qf_vec3 qf_quat_rotate(qf_quat q, qf_vec3 v)
{
    if (!finite3(v)) return qfi_vec3(0.0f, 0.0f, 0.0f);
    float s = two_over_norm2(&q);
    if (s == 0.0f) return v;
    qf_vec3 t = qfi_vec3(s * (q.y * v.z - q.z * v.y), s * (q.z * v.x - q.x * v.z),
                         s * (q.x * v.y - q.y * v.x));
    return qfi_vec3(v.x + q.w * t.x + (q.y * t.z - q.z * t.y),
                    v.y + q.w * t.y + (q.z * t.x - q.x * t.z),
                    v.z + q.w * t.z + (q.x * t.y - q.y * t.x));
}

#define QF_MATRIX_TOLERANCE 1e-2f

qf_status qf_quat_from_matrix(const float *m, int row_stride, qf_quat *out)
{
    if (!out) return QF_ERR_NULL;
    *out = QF_QUAT_IDENTITY;
    if (!m) return QF_ERR_NULL;
    if (row_stride != 3 && row_stride != 4) return QF_ERR_PARAM;
    float r[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            r[i][j] = m[i * row_stride + j];
            if (!isfinite(r[i][j])) return QF_REJECT_NONFINITE;
        }
    /* Columns orthonormal within the tolerance (Gram matrix near I) and a
     * proper rotation (det > 0, not a reflection). Huge entries overflow to
     * inf here and fail the test, so later arithmetic is safe. */
    float gram_diag[3] = {0.0f, 0.0f, 0.0f};
    for (int i = 0; i < 3; i++)
        for (int j = i; j < 3; j++) {
            float g = r[0][i] * r[0][j] + r[1][i] * r[1][j] + r[2][i] * r[2][j];
            if (i == j) gram_diag[i] = g;
            if (!(fabsf(g - (i == j ? 1.0f : 0.0f)) <= QF_MATRIX_TOLERANCE))
                return QF_REJECT_NONUNIT;
        }
    /* Remove a uniform scale (mean column length) so that Shepperd's
     * formulas, which mix the diagonal with the constant 1, see a rotation:
     * a matrix that is s R gives exactly the quaternion of R. */
    float inv_scale = 1.0f / sqrtf((gram_diag[0] + gram_diag[1] + gram_diag[2]) / 3.0f);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            r[i][j] *= inv_scale;
    float det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1]) -
                r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0]) +
                r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
    if (!(det > 0.0f)) return QF_REJECT_NONUNIT;

    /* Shepperd (1978): 4w^2 = 1 + tr, 4x^2 = 1 + 2 r00 - tr, ...; take the
     * largest of the four as pivot (its square is >= 1/4 of the sum, so the
     * division below is by >= ~1) and get the others from the off-diagonal
     * sums and differences. Well conditioned for every rotation, 180 degrees
     * included. */
    float tr = r[0][0] + r[1][1] + r[2][2];
    qf_quat q;
    if (tr >= r[0][0] && tr >= r[1][1] && tr >= r[2][2]) {
        float p = sqrtf(1.0f + tr), s = 0.5f / p;
        q = qfi_quat(0.5f * p, (r[2][1] - r[1][2]) * s, (r[0][2] - r[2][0]) * s,
                     (r[1][0] - r[0][1]) * s);
    } else if (r[0][0] >= r[1][1] && r[0][0] >= r[2][2]) {
        float p = sqrtf(1.0f + r[0][0] - r[1][1] - r[2][2]), s = 0.5f / p;
        q = qfi_quat((r[2][1] - r[1][2]) * s, 0.5f * p, (r[0][1] + r[1][0]) * s,
                     (r[0][2] + r[2][0]) * s);
    } else if (r[1][1] >= r[2][2]) {
        float p = sqrtf(1.0f - r[0][0] + r[1][1] - r[2][2]), s = 0.5f / p;
        q = qfi_quat((r[0][2] - r[2][0]) * s, (r[0][1] + r[1][0]) * s, 0.5f * p,
                     (r[1][2] + r[2][1]) * s);
    } else {
        float p = sqrtf(1.0f - r[0][0] - r[1][1] + r[2][2]), s = 0.5f / p;
        q = qfi_quat((r[1][0] - r[0][1]) * s, (r[0][2] + r[2][0]) * s, (r[1][2] + r[2][1]) * s,
                     0.5f * p);
    }
    q = qfi_normalize_fast(q); /* the matrix may be up to 1e-2 off orthonormal */
    if (q.w < 0.0f) q = qfi_scale(q, -1.0f);
    *out = q;
    return QF_OK;
}

/* Homogeneous form with 2/|q|^2, so a non-unit q gives the matrix of q/|q|;
 * NaN/Inf or zero gives the identity matrix. */
void qf_quat_to_matrix(qf_quat q, float m[9])
{
    if (!m) return;
    float s = two_over_norm2(&q);
    if (s == 0.0f) q = QF_QUAT_IDENTITY, s = 2.0f;
    float xx = s * q.x * q.x, yy = s * q.y * q.y, zz = s * q.z * q.z;
    float xy = s * q.x * q.y, xz = s * q.x * q.z, yz = s * q.y * q.z;
    float wx = s * q.w * q.x, wy = s * q.w * q.y, wz = s * q.w * q.z;
    m[0] = 1.0f - (yy + zz), m[1] = xy - wz, m[2] = xz + wy;
    m[3] = xy + wz, m[4] = 1.0f - (xx + zz), m[5] = yz - wx;
    m[6] = xz - wy, m[7] = yz + wx, m[8] = 1.0f - (xx + yy);
}
