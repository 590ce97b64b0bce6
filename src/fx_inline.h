/* SPDX-License-Identifier: MIT */
/*
 * Internal: integer kernels of the fixed-point build (formats in
 * include/qfilter/fx.h). Right shifts of negative int64 values are
 * arithmetic on every compiler qfilter supports (gcc, clang, arm-none-eabi);
 * no left shift is ever applied to a negative value (multiplications are
 * used instead), so UBSan has nothing to report.
 */
#ifndef QFILTER_FX_INLINE_H
#define QFILTER_FX_INLINE_H

#include "qfilter/fx.h"

/* |q|^2 below (1e-6)^2 in Q58 (the squared norm of Q1.30 components, each
 * square shifted right by 2 so four of them cannot overflow) is degenerate */
#define QFI_FX_MIN_NORM2_Q58 288230u

/* Exact 32 x 32 -> 64-bit products, where a result needs the full range or
 * exactness (guard decisions, positions, DES and Kalman updates, the public
 * qf_fx_quat_mul): one SMULL/UMULL on ARMv7-M (M3, M4) and x86-64. ARMv6-M
 * (M0/M0+) has no long multiply: gcc would call the general 64 x 64
 * __aeabi_lmul on sign-extended operands; src/fx_quat.c has an exact
 * 32 x 32 form from four 16 x 16 MULS with an explicit carry, out of line
 * (30 instructions; inlined, gcc's int64 code spills). The filter step's
 * other products are the split products below. */
#if defined(__ARM_ARCH_6M__)
int64_t qfi_fx_mul64_v6m(int32_t a, int32_t b);
uint64_t qfi_fx_umul64_v6m(uint32_t a, uint32_t b);
static inline int64_t qfi_fx_mul64(int32_t a, int32_t b) { return qfi_fx_mul64_v6m(a, b); }
static inline uint64_t qfi_fx_umul64(uint32_t a, uint32_t b) { return qfi_fx_umul64_v6m(a, b); }
#else
static inline int64_t qfi_fx_mul64(int32_t a, int32_t b) { return (int64_t)a * b; }
static inline uint64_t qfi_fx_umul64(uint32_t a, uint32_t b) { return (uint64_t)a * b; }
#endif

static inline int32_t qfi_fx_sat32(int64_t v)
{
    return v > INT32_MAX ? INT32_MAX : v < INT32_MIN ? INT32_MIN : (int32_t)v;
}

static inline int32_t qfi_fx_neg(int32_t v) { return v == INT32_MIN ? INT32_MAX : -v; }

/* a b >> 30 for Q1.30 operands whose product is known to fit (|a b| < 2) */
static inline int32_t qfi_fx_mul30(int32_t a, int32_t b)
{
    return (int32_t)((qfi_fx_mul64(a, b)) >> 30);
}

static inline int qfi_fx_clz64(uint64_t x) { return __builtin_clzll(x); }

/* Seed table for 1/sqrt(y), y = k/16, k = 4..16, Q1.30 (exact roundings). */
static const uint32_t qfi_fx_rsqrt_seed[13] = {
    2147483648u, 1920767767u, 1753413056u, 1623345051u, 1518500250u, 1431655765u, 1358187913u,
    1294981364u, 1239850262u, 1191209601u, 1147878294u, 1108955787u, 1073741824u};

/* 1/sqrt(x) for x > 0 holding a value with an even number `frac` of
 * fractional bits: returns r, Q2.30 in (1, 2], and *exp2 with
 * 1/sqrt(x) = r 2^exp2 (r < 2^31: int32). The mantissa y in [1/4, 1) seeds by linear
 * interpolation in the table (relative error below 0.6 %), then two Newton
 * steps r <- r (3 - y r^2) / 2 bring it below 5e-9 (quadratic convergence);
 * Newton from above ends at or just below the root, so r fits uint32. */
static inline int32_t qfi_fx_rsqrt(uint64_t x, int frac, int *exp2)
{
    const int s = qfi_fx_clz64(x) & ~1;
    const uint64_t xn = x << s;
    const uint32_t y = (uint32_t)(xn >> 32); /* y / 2^32 in [1/4, 1) */
    const unsigned i = (y >> 28) - 4u;
    const uint32_t f = (y >> 12) & 0xFFFFu;
    uint32_t r =
        qfi_fx_rsqrt_seed[i] -
        (uint32_t)(qfi_fx_umul64(qfi_fx_rsqrt_seed[i] - qfi_fx_rsqrt_seed[i + 1], f) >> 16);
    /* every product is 32 x 32 -> 64 bits (one instruction on ARMv7-M):
     * r^2 in Q29 fits uint32 (r <= 2^31), and 3 - y r^2 < 3 in Q30 too */
    for (int k = 0; k < 2; k++) {
        const uint32_t r2 = (uint32_t)(qfi_fx_umul64(r, r) >> 31); /* 1/y, Q29 */
        const uint32_t t = (uint32_t)(qfi_fx_umul64(r2, y) >> 31); /* y r^2 ~ 1, Q30 */
        const uint32_t g = 3u * (uint32_t)QF_FX_ONE - t;           /* 3 - y r^2, Q30 */
        r = (uint32_t)(qfi_fx_umul64(r, g) >> 31);
    }
    *exp2 = (s + frac - 64) / 2;
    /* r = 2 (exactly 2^31) only for y = 1/4: one ulp less keeps it int32 */
    return r > (uint32_t)INT32_MAX ? INT32_MAX : (int32_t)r;
}

/* 1/sqrt(x) in Q1.30 for x (frac fractional bits) with 1/sqrt(x) in
 * [1/64, 2): the callers' arguments lie well inside. */
static inline int64_t qfi_fx_rsqrt_q30(uint64_t x, int frac)
{
    int e;
    const int64_t r = qfi_fx_rsqrt(x, frac, &e);
    return e >= 0 ? r * ((int64_t)1 << e) : r >> -e;
}

/* c r 2^e in Q1.30 for a Q1.30 component c: shift 30 - e >= 1 by the
 * callers' ranges */
static inline int32_t qfi_fx_scale_norm(int32_t c, int32_t r, int e)
{
    const int sh = 30 - e;
    const int64_t v = qfi_fx_mul64(c, r);
    return qfi_fx_sat32((v + ((int64_t)1 << (sh - 1))) >> sh);
}

/* Squared norm of a Q1.30 quaternion in Q58 (cannot overflow). */
static inline uint64_t qfi_fx_norm2_q58(qf_fx_quat q)
{
    return ((uint64_t)(qfi_fx_mul64(q.w, q.w)) >> 2) + ((uint64_t)(qfi_fx_mul64(q.x, q.x)) >> 2) +
           ((uint64_t)(qfi_fx_mul64(q.y, q.y)) >> 2) + ((uint64_t)(qfi_fx_mul64(q.z, q.z)) >> 2);
}

/* q / |q| for |q|^2 >= QFI_FX_MIN_NORM2_Q58 (callers test); n2 its Q58 norm */
static inline qf_fx_quat qfi_fx_scale_unit(qf_fx_quat q, uint64_t n2)
{
    int e;
    const int32_t r = qfi_fx_rsqrt(n2, 58, &e);
    qf_fx_quat u = {qfi_fx_scale_norm(q.w, r, e), qfi_fx_scale_norm(q.x, r, e),
                    qfi_fx_scale_norm(q.y, r, e), qfi_fx_scale_norm(q.z, r, e)};
    return u;
}

/* Normalise an int64 Q30 vector of any size: brought to 30 significant
 * bits first (shifted down, or multiplied up: small sums keep their
 * precision), then scaled. 0 if |v| < 1e-6. */
static inline int qfi_fx_normalise64(const int64_t v[4], qf_fx_quat *out)
{
    uint64_t m = 0;
    for (int c = 0; c < 4; c++)
        m |= v[c] < 0 ? (uint64_t)0 - (uint64_t)v[c] : (uint64_t)v[c];
    if (m == 0) return 0;
    const int shift = (64 - qfi_fx_clz64(m)) - 30; /* bit length - 30 */
    qf_fx_quat q;
    if (shift > 0) {
        q.w = (int32_t)(v[0] >> shift);
        q.x = (int32_t)(v[1] >> shift);
        q.y = (int32_t)(v[2] >> shift);
        q.z = (int32_t)(v[3] >> shift);
    } else {
        const qf_fx_quat raw = {(int32_t)v[0], (int32_t)v[1], (int32_t)v[2], (int32_t)v[3]};
        if (qfi_fx_norm2_q58(raw) < QFI_FX_MIN_NORM2_Q58) return 0;
        const int32_t up = (int32_t)1 << -shift; /* multiply: no left shift of negatives */
        q.w = raw.w * up;
        q.x = raw.x * up;
        q.y = raw.y * up;
        q.z = raw.z * up;
    }
    *out = qfi_fx_scale_unit(q, qfi_fx_norm2_q58(q));
    return 1;
}

/* ---- products for ARMv6-M (Cortex-M0/M0+): MULS only ------------------------
 * ARMv6-M has no long multiply, so an exact 32 x 32 -> 64-bit product costs
 * four MULS and a 64-bit sum (~40 instructions with the call). The kernels
 * of a filter step therefore use a 3-MULS product on split operands,
 * v = h 2^16 + l with l in [-2^15, 2^15) (signed low half, so the dropped
 * l l' term has mean 0):
 *     (a b) >> 30 ~ 4 ah bh + (ah bl + al bh) >> 14,
 * dropping al bl / 2^30 (|.| <= 1 ulp = 2^-30 per product). The same
 * integer formula runs on every target (host, M3, M4, M0+), so outputs stay
 * bit-identical between the host and every firmware. Operands are split
 * once and reused by every product they enter. Preconditions: |v| <=
 * 2^31 - 2^15 (every caller's operand is a unit component or a Q1.30/Q3.28
 * value far inside its range). */
typedef struct qfi_fx_sp {
    int32_t h, l;
} qfi_fx_sp;

static inline qfi_fx_sp qfi_fx_split(int32_t v)
{
    qfi_fx_sp s;
    s.l = (int16_t)v; /* the low half, sign-extended (modular conversion, one SXTH) */
    /* exact: v - l is a multiple of 2^16; an arithmetic shift on every supported
     * compiler (implementation-defined, not undefined, for negative values) */
    // cppcheck-suppress shiftNegativeLHS
    s.h = (v - s.l) >> 16;
    return s;
}

/* (a b) >> sh for 16 <= sh <= 32 from split operands when |ah bh| 2^(32 - sh)
 * fits int32: error in (-2 - d, d] ulp of the result, two floors and the
 * dropped al bl (d = 2^(30 - sh): |al bl| <= 2^30), so |error| < 3 ulp at
 * sh = 30 (the Horner steps). */
static inline int32_t qfi_fx_mulsp(qfi_fx_sp a, qfi_fx_sp b, int sh)
{
    return a.h * b.h * (1 << (32 - sh)) + ((a.h * b.l) >> (sh - 16)) + ((a.l * b.h) >> (sh - 16));
}

/* qfi_fx_mulsp with the two cross terms rounded to nearest: |error| <= 1 +
 * 2^(30 - sh) ulp (two roundings, the dropped al bl); 0 for a zero
 * operand. */
static inline int32_t qfi_fx_mulsp_rn(qfi_fx_sp a, qfi_fx_sp b, int sh)
{
    const int32_t half = 1 << (sh - 17);
    return a.h * b.h * (1 << (32 - sh)) + ((a.h * b.l + half) >> (sh - 16)) +
           ((a.l * b.h + half) >> (sh - 16));
}

/* (a b + 2^(sh-1)) >> sh, 16 < sh <= 30, from split operands with the
 * fourth product al bl included: |error| <= 1 ulp (the last step of a
 * polynomial, where the error is not damped by later steps, and products
 * whose result has few integer bits). Needs |ah bh| 2^(32 - sh) < 2^31
 * and |ah bl| + |al bh| < 2^31 - 2^15. */
static inline int32_t qfi_fx_mulsp4(qfi_fx_sp a, qfi_fx_sp b, int sh)
{
    return a.h * b.h * (1 << (32 - sh)) +
           ((a.h * b.l + a.l * b.h + ((a.l * b.l) >> 16) + (1 << (sh - 17))) >> (sh - 16));
}

/* (a b + 2^(sh-1)) >> sh, 16 < sh <= 30, dropping al bl, with one rounding
 * of the two cross terms together: needs |ah bl| + |al bh| < 2^31 - 2^15
 * and |ah bh| 2^(32 - sh) < 2^31. |error| <= 0.5 + 2^(30 - sh) ulp; 0 for a
 * zero operand. */
static inline int32_t qfi_fx_mulsp_rn1(qfi_fx_sp a, qfi_fx_sp b, int sh)
{
    return a.h * b.h * (1 << (32 - sh)) + ((a.h * b.l + a.l * b.h + (1 << (sh - 17))) >> (sh - 16));
}

/* sum_k t_k x_k >> sh for a vec3 ring, each product by qfi_fx_mulsp_rn1,
 * summed in int32: for callers that have bounded every product (|t| < 4,
 * |x_c| <= pi/2 + 1e-8 in Q3.28, so |th xh| 2^(32 - sh) < 2^31 for
 * sh >= 29 and |th xl| + |tl xh| < 2^30 + 2^28) and the whole sum
 * (sum |t| |x| below the output range) at init. Error <= 1.5 ulp per
 * term, unbiased; 0 when every x is 0. */
static inline qf_fx_vec3 qfi_fx_tap_sum32(const int32_t *t, const qf_fx_vec3 *x, int n, int sh)
{
    int32_t sx = 0, sy = 0, sz = 0;
    for (int k = 0; k < n; k++) {
        const qfi_fx_sp ts = qfi_fx_split(t[k]);
        sx += qfi_fx_mulsp_rn1(ts, qfi_fx_split(x[k].x), sh);
        sy += qfi_fx_mulsp_rn1(ts, qfi_fx_split(x[k].y), sh);
        sz += qfi_fx_mulsp_rn1(ts, qfi_fx_split(x[k].z), sh);
    }
    const qf_fx_vec3 r = {sx, sy, sz};
    return r;
}

/* 1 where a 32 x 32 -> 64-bit product takes several instructions (ARMv6-M):
 * there, exact sums whose taps allow it use qfi_fx_tap_sum_pos_t16 instead
 * (the same values, so the choice is invisible in the outputs) */
#if defined(__ARM_ARCH_6M__)
#define QFI_FX_NO_LONG_MUL 1
#else
#define QFI_FX_NO_LONG_MUL 0
#endif

/* 1 when every tap has zero low 16 bits (t = th 2^16: dyadic taps such as
 * binomial/16 masks, kernels and weights), which qfi_fx_tap_sum_pos_t16
 * needs */
static inline int qfi_fx_taps16(const int32_t *t, int n)
{
    int ok = 1;
    for (int k = 0; k < n; k++)
        ok = ok && (t[k] & 0xFFFF) == 0;
    return ok;
}

/* sum_k t_k x_k >> 30 over a position ring, exact (the same value as the
 * int64 sum of qfi_fx_mul64) and saturated, for taps with zero low halves
 * and sum |t| <= 3.99 (checked at init): t x = th xh 2^32 + th xl 2^16 with
 * x = xh 2^16 + xl (xl signed, xh <= 2^15 for any int32), so two MULS per
 * term and two int32 sums, |sum th xh| <= 3.99 2^14 2^15 < 2^31 and the
 * same for sum th xl; floor(S / 2^30) = 4 sum th xh + floor(sum th xl / 2^14).
 * xh = (x >> 16) + (xl < 0) has no overflow for any int32 x. */
static inline qf_fx_pos qfi_fx_tap_sum_pos_t16(const int32_t *t, const qf_fx_pos *x, int n)
{
    int32_t hx = 0, lx = 0, hy = 0, ly = 0, hz = 0, lz = 0;
    for (int k = 0; k < n; k++) {
        const int32_t th = t[k] >> 16;
        int32_t l = (int16_t)x[k].x;
        hx += th * ((x[k].x >> 16) + (int32_t)((uint32_t)l >> 31));
        lx += th * l;
        l = (int16_t)x[k].y;
        hy += th * ((x[k].y >> 16) + (int32_t)((uint32_t)l >> 31));
        ly += th * l;
        l = (int16_t)x[k].z;
        hz += th * ((x[k].z >> 16) + (int32_t)((uint32_t)l >> 31));
        lz += th * l;
    }
    const qf_fx_pos r = {qfi_fx_sat32((int64_t)hx * 4 + (lx >> 14)),
                         qfi_fx_sat32((int64_t)hy * 4 + (ly >> 14)),
                         qfi_fx_sat32((int64_t)hz * 4 + (lz >> 14))};
    return r;
}

/* sum of four signed products of split unit components, Q1.30: the sign
 * pattern s1..s3 (+-1, constants after inlining) applies to terms 1..3.
 * hh, and the two cross sums, are each bounded by Cauchy-Schwarz:
 * |sum ah bh| <= (2^14 + 2)^2, |sum ah bl| <= (2^14 + 2) 2^16 < 2^31, so
 * each fits int32; the cross sums are shifted before they are added.
 * Error: the dropped sum al bl' <= |aL| |bL| / 2^30 <= 4 ulp, the floors
 * -2..0 ulp, +1 recentres them: |error| <= 5 ulp (4.7e-9). */
static inline int32_t qfi_fx_dot4sp(const qfi_fx_sp a[4], qfi_fx_sp b0, qfi_fx_sp b1, qfi_fx_sp b2,
                                    qfi_fx_sp b3, int s1, int s2, int s3)
{
    const int32_t hh =
        a[0].h * b0.h + s1 * (a[1].h * b1.h) + s2 * (a[2].h * b2.h) + s3 * (a[3].h * b3.h);
    const int32_t hl =
        a[0].h * b0.l + s1 * (a[1].h * b1.l) + s2 * (a[2].h * b2.l) + s3 * (a[3].h * b3.l);
    const int32_t lh =
        a[0].l * b0.h + s1 * (a[1].l * b1.h) + s2 * (a[2].l * b2.h) + s3 * (a[3].l * b3.h);
    return hh * 4 + (hl >> 14) + (lh >> 14) + 1;
}

/* Hamilton product of unit quaternions (components <= 1 + 2^-29), by
 * qfi_fx_dot4sp: |error| <= 5 ulp per component, |result| <= 1 + 2^-27,
 * so no saturation is needed. Written once for c = 1, a b, and c = -1,
 * conj(a) b (negating a's vector part flips the sign of every term it
 * enters); a macro that defines each function, so each has the constant
 * signs of its own (the code of two functions written out). */
#define QFI_FX_MUL_UNIT_DEFINE(name, c)                                                            \
    static inline qf_fx_quat name(qf_fx_quat a, qf_fx_quat b)                                      \
    {                                                                                              \
        const qfi_fx_sp A[4] = {qfi_fx_split(a.w), qfi_fx_split(a.x), qfi_fx_split(a.y),           \
                                qfi_fx_split(a.z)};                                                \
        const qfi_fx_sp bw = qfi_fx_split(b.w), bx = qfi_fx_split(b.x), by = qfi_fx_split(b.y),    \
                        bz = qfi_fx_split(b.z);                                                    \
        qf_fx_quat r;                                                                              \
        r.w = qfi_fx_dot4sp(A, bw, bx, by, bz, -(c), -(c), -(c));                                  \
        r.x = qfi_fx_dot4sp(A, bx, bw, bz, by, (c), (c), -(c));                                    \
        r.y = qfi_fx_dot4sp(A, by, bz, bw, bx, -(c), (c), (c));                                    \
        r.z = qfi_fx_dot4sp(A, bz, by, bx, bw, (c), -(c), (c));                                    \
        return r;                                                                                  \
    }

/* a b for unit a, b */
QFI_FX_MUL_UNIT_DEFINE(qfi_fx_mul_unit, 1)
/* conj(a) b for unit a, b */
QFI_FX_MUL_UNIT_DEFINE(qfi_fx_between_unit, -1)

/* src/fx_quat.c */
qf_fx_vec3 qfi_fx_log(qf_fx_quat q);
qf_fx_quat qfi_fx_exp_scaled(qf_fx_vec3 v, int32_t tau_q24);
qf_fx_quat qfi_fx_exp(qf_fx_vec3 v);

/* position helpers */
static inline qf_fx_pos qfi_fx_pos(int32_t x, int32_t y, int32_t z)
{
    qf_fx_pos p = {x, y, z};
    return p;
}

/* sum_k t_k x_k >> 30 over a position window, exact and saturated (the FIR
 * kernels and the predictor's trace weights, Q1.30, sum |t| <= 3.99 checked
 * at init): on ARMv6-M two MULS per term when every tap has zero low halves
 * (taps16 = qfi_fx_taps16(t, n), set at init), else 32 x 32 -> 64-bit
 * products; both give the same value */
static inline qf_fx_pos qfi_fx_pos_tap_sum(const int32_t *t, const qf_fx_pos *x, int n, int taps16)
{
    if (QFI_FX_NO_LONG_MUL && taps16) return qfi_fx_tap_sum_pos_t16(t, x, n);
    int64_t sx = 0, sy = 0, sz = 0;
    for (int k = 0; k < n; k++) {
        sx += qfi_fx_mul64(t[k], x[k].x);
        sy += qfi_fx_mul64(t[k], x[k].y);
        sz += qfi_fx_mul64(t[k], x[k].z);
    }
    return qfi_fx_pos(qfi_fx_sat32(sx >> 30), qfi_fx_sat32(sy >> 30), qfi_fx_sat32(sz >> 30));
}

#endif
