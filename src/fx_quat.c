/* SPDX-License-Identifier: MIT */
/*
 * Fixed-point quaternion functions and conversions (formats: qfilter/fx.h).
 *
 * The kernels of a filter step are built for ARMv6-M (Cortex-M0/M0+, MULS
 * only: src/fx_inline.h's split products) and run unchanged on every
 * target, so every build gives the same bits.
 *
 * log (half-angle vector of the shorter of q, -q). For unit q = (w, v),
 * w >= 0 after the sign choice, theta = acos(w) in [0, pi/2] and
 *     log q = v theta / sin(theta) = v G(1 - w),
 * G(u) = theta / sin(theta) at cos(theta) = 1 - u, analytic in u up to
 * u = 2 (theta = pi): one degree-10 polynomial covers the whole short arc
 * (relative error <= 1.3e-8), with neither a square root nor a division
 * (G is smooth, so 1 - w needs no extra precision at small angles: G(u) =
 * 1 + u/3 + ..., and v carries the angle). This replaced the half-angle
 * asin series with a 1/sqrt (seed + two Newton steps), which on ARMv6-M
 * cost 3.5 times as much.
 *
 * exp: for |v| <= pi/2, cos|v| and sin|v|/|v| by degree-5 polynomials in
 * u = (|v|/2)^2 <= (pi/4)^2; for pi/2 < |v| <= pi the same on v/2 and
 * exp(v) = exp(v/2)^2 = (2 c^2 - 1, 2 c s); beyond (exp_scaled with large
 * horizons, huge kernels), |v| and the axis from 1/sqrt(|v|^2), the angle
 * (Q30, int64) reduced modulo pi/2 against pi/2 in Q60 (error 2^-30 rad
 * per quarter turn), polynomials on the remainder and the quadrant's signs.
 */
#include <math.h>

#include "fx_inline.h"

/* exp beyond pi (exp_large): polynomials in t = phi^2, Q1.30, lowest power
 * first, least-squares fits on 4000 Chebyshev nodes (near-minimax; tools:
 * numpy polyfit). Max error with the coefficients rounded to Q1.30, over a
 * dense grid: cos(sqrt t) and sin(sqrt t)/sqrt t on [0, 0.62] (a reduced
 * angle |phi| <= pi/4 and its rounding margin): 2.5e-10 and 3.0e-10. */
static const int32_t cos_coef[5] = {1073741824, -536870908, 44739188, -1491062, 26175};
static const int32_t sinc_coef[5] = {1073741824, -178956970, 8947844, -213022, 2918};

/* G(u) = theta / sin(theta) with cos(theta) = 1 - u, u in [0, 1] (theta in
 * [0, pi/2], the short arc): analytic in u up to its singularity at u = 2
 * (theta = pi), so one degree-10 polynomial covers the whole arc (a plain
 * least-squares fit on Chebyshev nodes errs 2.8e-9). The coefficients are
 * refitted against the integer evaluation (Horner with qfi_fx_mulsp, whose
 * floors lose about 1 ulp per step; three rounds of fitting the residual),
 * which errs <= 1.3e-8 over [0, 1] (relative: G >= 1) and 9e-10 at
 * u = 1 (theta = pi/2). Largest partial sum pi/2 < 2. */
static const int32_t log_coef[11] = {1073741825, 357913589, 143181291, 61106146,  29253016, 3433844,
                                     30417241,   -39821593, 46197643,  -26564356, 7771068};

#define PIO2_Q30        1686629713
#define PIO2_Q60        1811004864519280640LL
#define PIO2_Q30_HI     ((int64_t)(PIO2_Q60 >> 30))
#define PIO2_Q30_LO     ((int64_t)(PIO2_Q60 & 0x3FFFFFFFLL))
#define TWO_OVER_PI_Q21 1335088

/* sum c_k t^k in Q1.30 for 0 <= t < 1: every partial sum stays below 2 in
 * magnitude, so the products are 32 x 32 bits */
static inline int32_t horner(const int32_t *c, int n, int32_t t)
{
    int32_t acc = c[n - 1];
    for (int k = n - 2; k >= 0; k--)
        acc = c[k] + (int32_t)((qfi_fx_mul64(acc, t)) >> 30);
    return acc;
}

qf_fx_vec3 qfi_fx_log(qf_fx_quat q)
{
    int32_t w = q.w, x = q.x, y = q.y, z = q.z;
    if (w < 0) {
        w = qfi_fx_neg(w);
        x = qfi_fx_neg(x);
        y = qfi_fx_neg(y);
        z = qfi_fx_neg(z);
    }
    /* log q = v theta / sin(theta) = v G(1 - w): one polynomial over the
     * whole short arc, no square root (see log_coef) */
    const qfi_fx_sp zs = qfi_fx_split(QF_FX_ONE - w);
    int32_t g = log_coef[10];
    for (int k = 9; k >= 0; k--)
        g = log_coef[k] + qfi_fx_mulsp(qfi_fx_split(g), zs, 30);
    const qfi_fx_sp gs = qfi_fx_split(g);
    /* Q1.30 x Q1.30 -> Q3.28, rounded (a zero component stays zero) */
    qf_fx_vec3 v = {qfi_fx_mulsp_rn(qfi_fx_split(x), gs, 32),
                    qfi_fx_mulsp_rn(qfi_fx_split(y), gs, 32),
                    qfi_fx_mulsp_rn(qfi_fx_split(z), gs, 32)};
    return v;
}

/* cos(2 sqrt u) and sin(2 sqrt u) / (2 sqrt u), u = (theta/2)^2 in Q1.30 up to
 * (pi/4)^2 (theta <= pi/2): degree 5, refitted against this integer
 * evaluation (qfi_fx_mulsp steps, the last qfi_fx_mulsp4): <= 1.8e-9 and
 * 1.7e-9 over [0, (pi/4)^2]; 1 at u = 0 exactly. Partial sums in
 * [-2, 2/3] (cos) and [-2/3, 2/15] (sinc). */
static const int32_t cos_u_coef[6] = {1073741824, -2147483620, 715827355,
                                      -95440050,  6805932,     -286374};
static const int32_t sinc_u_coef[6] = {1073741824, -715827880, 143165545,
                                       -13634574,  756688,     -26322};

static int32_t poly_u(const int32_t c[6], qfi_fx_sp u)
{
    int32_t acc = c[5];
    for (int k = 4; k >= 1; k--)
        acc = c[k] + qfi_fx_mulsp(qfi_fx_split(acc), u, 30);
    return c[0] + qfi_fx_mulsp4(qfi_fx_split(acc), u, 30);
}

/* |v|^2 >> sh for Q3.28 components, rounded to within 1 ulp: the exact
 * square sum of the split halves. sh = 28 (|v_c| <= pi/2) gives (|v|/2)^2
 * in Q1.30, sh = 30 (|v_c| <= pi) (|v|/4)^2; every partial sum fits int32
 * (h <= 12868, 3 h^2 2^(32 - sh) < 2^31) and the low squares uint32. */
static int32_t half_angle_sq(const int32_t v[3], int sh)
{
    int32_t hh = 0, hl = 0;
    uint32_t ll = 0;
    for (int c = 0; c < 3; c++) {
        const qfi_fx_sp s = qfi_fx_split(v[c]);
        hh += s.h * s.h;
        hl += s.h * s.l;
        ll += (uint32_t)(s.l * s.l);
    }
    return hh * (1 << (32 - sh)) + ((hl + (1 << (sh - 18))) >> (sh - 17)) +
           (int32_t)((ll + (1u << (sh - 1))) >> sh);
}

#define PIO2_Q28    421657428 /* pi/2 in Q3.28 */
#define PI_Q28      843314857 /* pi */
#define PIO4_SQ_Q30 662337939 /* (pi/4)^2 in Q1.30 */

/* exp(v) for |v| <= pi (Q3.28 components), or 0 when |v| is beyond: up to
 * pi/2 from the polynomials directly (u = (|v|/2)^2), beyond from the half
 * angle and exp(v) = exp(v/2)^2 = (2 c^2 - 1, 2 c s v/2), c = cos|v/2| <=
 * cos(pi/4), so no product overflows. */
static int exp_poly(const int32_t v[3], qf_fx_quat *out)
{
    int32_t m = 0;
    for (int c = 0; c < 3; c++) {
        const int32_t a = v[c] < 0 ? qfi_fx_neg(v[c]) : v[c];
        m = a > m ? a : m;
    }
    if (m > PI_Q28) return 0;
    int half = m > PIO2_Q28;
    int32_t u = half ? 0 : half_angle_sq(v, 28);
    if (half || u > PIO4_SQ_Q30) {
        half = 1;
        u = half_angle_sq(v, 30);
        if (u > PIO4_SQ_Q30) return 0;
    }
    const qfi_fx_sp us = qfi_fx_split(u);
    const int32_t c = poly_u(cos_u_coef, us);
    const qfi_fx_sp sc = qfi_fx_split(poly_u(sinc_u_coef, us));
    const int sh = half ? 29 : 28; /* Q3.28 x Q1.30 -> Q1.30, halved when half */
    qf_fx_quat q = {c, qfi_fx_mulsp4(qfi_fx_split(v[0]), sc, sh),
                    qfi_fx_mulsp4(qfi_fx_split(v[1]), sc, sh),
                    qfi_fx_mulsp4(qfi_fx_split(v[2]), sc, sh)};
    if (half) {
        const qfi_fx_sp cs = qfi_fx_split(c);
        q.w = qfi_fx_mulsp_rn(cs, cs, 29) - QF_FX_ONE;
        q.x = qfi_fx_mulsp_rn(cs, qfi_fx_split(q.x), 29);
        q.y = qfi_fx_mulsp_rn(cs, qfi_fx_split(q.y), 29);
        q.z = qfi_fx_mulsp_rn(cs, qfi_fx_split(q.z), 29);
    }
    *out = q;
    return 1;
}

/* exp(tau v) for any angle: v != 0 gives the axis, theta = tau |v| */
static qf_fx_quat exp_large(const int32_t v[3], uint64_t n2, int32_t tau_q24)
{
    int e;
    const int32_t r = qfi_fx_rsqrt(n2, 56, &e); /* 1/|v| = r 2^e */
    const int sh = 28 - e;
    int32_t a[3];
    int64_t mag = 0; /* |v| = v . axis, Q58 (each term < 2^61) */
    for (int c = 0; c < 3; c++) {
        const int64_t p = qfi_fx_mul64(v[c], r);
        a[c] = qfi_fx_sat32((p + ((int64_t)1 << (sh - 1))) >> sh); /* axis, Q30 */
        mag += qfi_fx_mul64(v[c], a[c]);
    }
    /* theta = |v| tau in Q30 (up to 128 x 8 sqrt 3 rad < 2^41): |v| in Q36
     * (< 2^41) times tau split in its high 19 and low 12 bits, so neither
     * product overflows and tau does not amplify a Q28 rounding of |v| */
    const int64_t mag36 = mag >> 22;
    const int64_t theta = tau_q24 == QF_FX_TAU_ONE ? mag >> 28
                                                   : ((mag36 * (tau_q24 >> 12)) >> 18) +
                                                         ((mag36 * (tau_q24 & 0xFFF)) >> 30);
    const int64_t k = (theta * TWO_OVER_PI_Q21 + ((int64_t)1 << 50)) >> 51; /* quarter turns */
    const int32_t phi = qfi_fx_sat32(theta - k * PIO2_Q30_HI - ((k * PIO2_Q30_LO) >> 30));
    const int32_t t = (int32_t)((qfi_fx_mul64(phi, phi)) >> 30);
    const int32_t cs = horner(cos_coef, 5, t);
    const int32_t sn = (int32_t)((qfi_fx_mul64(phi, horner(sinc_coef, 5, t))) >> 30);
    int32_t sin_t, cos_t;
    switch ((int)(k & 3)) {
    case 0:
        sin_t = sn;
        cos_t = cs;
        break;
    case 1:
        sin_t = cs;
        cos_t = -sn;
        break;
    case 2:
        sin_t = -sn;
        cos_t = -cs;
        break;
    default:
        sin_t = -cs;
        cos_t = sn;
        break;
    }
    qf_fx_quat q = {cos_t, qfi_fx_sat32((qfi_fx_mul64(sin_t, a[0])) >> 30),
                    qfi_fx_sat32((qfi_fx_mul64(sin_t, a[1])) >> 30),
                    qfi_fx_sat32((qfi_fx_mul64(sin_t, a[2])) >> 30)};
    return q;
}

static uint64_t norm2_vec(const int32_t v[3])
{
    return (uint64_t)(qfi_fx_mul64(v[0], v[0])) + (uint64_t)(qfi_fx_mul64(v[1], v[1])) +
           (uint64_t)(qfi_fx_mul64(v[2], v[2]));
}

qf_fx_quat qfi_fx_exp(qf_fx_vec3 v)
{
    const int32_t c[3] = {v.x, v.y, v.z};
    qf_fx_quat q;
    if (exp_poly(c, &q)) return q;
    return exp_large(c, norm2_vec(c), QF_FX_TAU_ONE);
}

qf_fx_quat qfi_fx_exp_scaled(qf_fx_vec3 v, int32_t tau_q24)
{
    if (tau_q24 <= 0) return QF_FX_QUAT_IDENTITY;
    const int32_t c[3] = {v.x, v.y, v.z};
    if (tau_q24 == QF_FX_TAU_ONE) return qfi_fx_exp(v);
    if ((tau_q24 & 0xFFFFFF) == 0) {
        /* an integer horizon k: tau v = k v exactly (the general path below
         * gives the same values), one MULS per component when |k v_c| stays
         * below pi: (|v_c| >> 16) k < pi 2^12 bounds |v_c| k below 2^30 */
        const int32_t k = tau_q24 >> 24;
        int32_t s[3];
        int small = 1;
        for (int i = 0; i < 3; i++) {
            const int32_t a = c[i] < 0 ? qfi_fx_neg(c[i]) : c[i];
            small = small && (a >> 16) * k < (PI_Q28 >> 16);
            s[i] = small ? c[i] * k : 0;
        }
        qf_fx_quat q;
        if (small && exp_poly(s, &q)) return q;
    }
    const int64_t s0 = (qfi_fx_mul64(c[0], tau_q24)) >> 24,
                  s1 = (qfi_fx_mul64(c[1], tau_q24)) >> 24,
                  s2 = (qfi_fx_mul64(c[2], tau_q24)) >> 24;
    const int64_t lim = PI_Q28; /* the polynomial range */
    if (s0 <= lim && s0 >= -lim && s1 <= lim && s1 >= -lim && s2 <= lim && s2 >= -lim) {
        const int32_t s[3] = {(int32_t)s0, (int32_t)s1, (int32_t)s2};
        qf_fx_quat q;
        if (exp_poly(s, &q)) return q;
    }
    return exp_large(c, norm2_vec(c), tau_q24);
}

#if defined(__ARM_ARCH_6M__)
/* a b = ah bh 2^32 + (ah bl + al bh) 2^16 + al bl with 16-bit halves (ah, bh
 * signed, al, bl unsigned): each partial product fits 32 bits, so MULS
 * gives it exactly. The two middle products are added to the (hi, lo)
 * words with an explicit carry: gcc's int64 arithmetic on ARMv6-M spills,
 * this form is 30 instructions instead of 42. */
int64_t qfi_fx_mul64_v6m(int32_t a, int32_t b)
{
    const int32_t ah = a >> 16, bh = b >> 16;
    const int32_t al = (int32_t)((uint32_t)a & 0xFFFFu), bl = (int32_t)((uint32_t)b & 0xFFFFu);
    uint32_t lo = (uint32_t)al * (uint32_t)bl;
    int32_t hi = ah * bh;
    const int32_t m1 = ah * bl, m2 = al * bh; /* each |.| < 2^31 */
    uint32_t t = lo + ((uint32_t)m1 << 16);
    hi += (m1 >> 16) + (t < lo);
    lo = t;
    t = lo + ((uint32_t)m2 << 16);
    hi += (m2 >> 16) + (t < lo);
    return (int64_t)(((uint64_t)(uint32_t)hi << 32) | t);
}

uint64_t qfi_fx_umul64_v6m(uint32_t a, uint32_t b)
{
    const uint32_t ah = a >> 16, bh = b >> 16, al = a & 0xFFFFu, bl = b & 0xFFFFu;
    uint32_t lo = al * bl, hi = ah * bh;
    const uint32_t m1 = ah * bl, m2 = al * bh;
    uint32_t t = lo + (m1 << 16);
    hi += (m1 >> 16) + (t < lo);
    lo = t;
    t = lo + (m2 << 16);
    hi += (m2 >> 16) + (t < lo);
    return ((uint64_t)hi << 32) | t;
}
#endif

/* ---- public wrappers ------------------------------------------------------ */
qf_fx_quat qf_fx_quat_mul(qf_fx_quat a, qf_fx_quat b)
{
    /* any int32 operands: each product < 2^62, pre-shifted by 2 so four sum
     * below 2^62 */
    const int64_t w = (qfi_fx_mul64(a.w, b.w) >> 2) - (qfi_fx_mul64(a.x, b.x) >> 2) -
                      (qfi_fx_mul64(a.y, b.y) >> 2) - (qfi_fx_mul64(a.z, b.z) >> 2);
    const int64_t x = (qfi_fx_mul64(a.w, b.x) >> 2) + (qfi_fx_mul64(a.x, b.w) >> 2) +
                      (qfi_fx_mul64(a.y, b.z) >> 2) - (qfi_fx_mul64(a.z, b.y) >> 2);
    const int64_t y = (qfi_fx_mul64(a.w, b.y) >> 2) - (qfi_fx_mul64(a.x, b.z) >> 2) +
                      (qfi_fx_mul64(a.y, b.w) >> 2) + (qfi_fx_mul64(a.z, b.x) >> 2);
    const int64_t z = (qfi_fx_mul64(a.w, b.z) >> 2) + (qfi_fx_mul64(a.x, b.y) >> 2) -
                      (qfi_fx_mul64(a.y, b.x) >> 2) + (qfi_fx_mul64(a.z, b.w) >> 2);
    const int64_t h = (int64_t)1 << 27;
    qf_fx_quat r = {qfi_fx_sat32((w + h) >> 28), qfi_fx_sat32((x + h) >> 28),
                    qfi_fx_sat32((y + h) >> 28), qfi_fx_sat32((z + h) >> 28)};
    return r;
}

qf_fx_quat qf_fx_quat_between(qf_fx_quat a, qf_fx_quat b)
{
    const qf_fx_quat c = {a.w, qfi_fx_neg(a.x), qfi_fx_neg(a.y), qfi_fx_neg(a.z)};
    return qf_fx_quat_mul(c, b);
}

int qf_fx_quat_normalise(qf_fx_quat q, qf_fx_quat *out)
{
    if (!out) return 0;
    const int64_t v[4] = {q.w, q.x, q.y, q.z};
    return qfi_fx_normalise64(v, out);
}

qf_fx_vec3 qf_fx_quat_log(qf_fx_quat q)
{
    qf_fx_quat u;
    /* the kernels assume unit input; normalise what is not (zero: 0) */
    if (!qf_fx_quat_normalise(q, &u)) {
        qf_fx_vec3 zero = {0, 0, 0};
        return zero;
    }
    return qfi_fx_log(u);
}

qf_fx_quat qf_fx_quat_exp(qf_fx_vec3 v) { return qfi_fx_exp(v); }

qf_fx_quat qf_fx_quat_exp_scaled(qf_fx_vec3 v, int32_t tau_q24)
{
    return qfi_fx_exp_scaled(v, tau_q24);
}

/* ---- conversions ------------------------------------------------------------ */
/* round to nearest; callers have checked the range */
static int32_t to_fixed(float f, float scale) { return (int32_t)lrintf(f * scale); }

qf_status qf_fx_quat_from_float(qf_quat q, qf_fx_quat *out)
{
    const float c[4] = {q.w, q.x, q.y, q.z};
    for (int k = 0; k < 4; k++)
        if (!isfinite(c[k])) return QF_REJECT_NONFINITE;
    for (int k = 0; k < 4; k++)
        if (!(fabsf(c[k]) < 1.9999999f)) return QF_REJECT_NONUNIT;
    if (!out) return QF_ERR_NULL;
    out->w = to_fixed(c[0], 1073741824.0f);
    out->x = to_fixed(c[1], 1073741824.0f);
    out->y = to_fixed(c[2], 1073741824.0f);
    out->z = to_fixed(c[3], 1073741824.0f);
    return QF_OK;
}

qf_quat qf_fx_quat_to_float(qf_fx_quat q)
{
    const float k = 1.0f / 1073741824.0f;
    qf_quat r = {(float)q.w * k, (float)q.x * k, (float)q.y * k, (float)q.z * k};
    return r;
}

static int pos_ok(float v) { return isfinite(v) && fabsf(v) < QF_FX_POS_MAX_M; }

qf_status qf_fx_sample_from_float(const qf_sample *in, qf_fx_sample *out)
{
    if (!in || !out) return QF_ERR_NULL;
    qf_fx_quat q;
    qf_status st = qf_fx_quat_from_float(in->q, &q);
    if (st != QF_OK) return st;
    qf_fx_pos p = {0, 0, 0};
    if (in->flags & QF_SAMPLE_POSITION) {
        if (!(pos_ok(in->p.x) && pos_ok(in->p.y) && pos_ok(in->p.z))) return QF_REJECT_NONFINITE;
        p.x = to_fixed(in->p.x, 1048576.0f);
        p.y = to_fixed(in->p.y, 1048576.0f);
        p.z = to_fixed(in->p.z, 1048576.0f);
    }
    out->t_ns = in->t_ns;
    out->q = q;
    out->p = p;
    out->flags = in->flags;
    return QF_OK;
}

void qf_fx_pose_to_float(const qf_fx_pose *in, qf_pose *out)
{
    if (!in || !out) return;
    const float k = 1.0f / 1048576.0f;
    out->q = qf_fx_quat_to_float(in->q);
    out->p.x = (float)in->p.x * k;
    out->p.y = (float)in->p.y * k;
    out->p.z = (float)in->p.z * k;
}

qf_fx_quat qf_fx_quat_from_wire16(const int16_t wxyz[4])
{
    qf_fx_quat q = {(int32_t)wxyz[0] * 65536, (int32_t)wxyz[1] * 65536, (int32_t)wxyz[2] * 65536,
                    (int32_t)wxyz[3] * 65536};
    return q;
}

qf_fx_quat qf_fx_quat_from_wire32(const int32_t wxyz[4])
{
    qf_fx_quat q = {wxyz[0], wxyz[1], wxyz[2], wxyz[3]};
    return q;
}

static int16_t to_wire16(int32_t c)
{
    const int32_t r = (int32_t)(((int64_t)c + 32768) >> 16);
    return (int16_t)(r > INT16_MAX ? INT16_MAX : r < INT16_MIN ? INT16_MIN : r);
}

void qf_fx_quat_to_wire16(qf_fx_quat q, int16_t wxyz[4])
{
    if (!wxyz) return;
    wxyz[0] = to_wire16(q.w);
    wxyz[1] = to_wire16(q.x);
    wxyz[2] = to_wire16(q.y);
    wxyz[3] = to_wire16(q.z);
}

qf_vec3 qf_fx_vec3_to_float(qf_fx_vec3 v)
{
    const float k = 1.0f / 268435456.0f;
    qf_vec3 r = {(float)v.x * k, (float)v.y * k, (float)v.z * k};
    return r;
}

static int32_t vec_comp(float f)
{
    if (!(f == f)) return 0;
    if (f >= 7.9999995f) return INT32_MAX;
    if (f <= -8.0f) return INT32_MIN;
    return to_fixed(f, 268435456.0f);
}

qf_fx_vec3 qf_fx_vec3_from_float(qf_vec3 v)
{
    qf_fx_vec3 r = {vec_comp(v.x), vec_comp(v.y), vec_comp(v.z)};
    return r;
}
