/* SPDX-License-Identifier: MIT */
/*
 * Internal: a normalised mantissa/exponent number and its reciprocal, for
 * the fixed-point 1€ filter (src/fx_oneeuro.c), whose cutoff
 * alpha = r / (1 + r), r = 2π f_c dt, spans more orders of magnitude than
 * any single Q format (f_c = min_cutoff + β|ω̂| from 1e-38 to ~1e40 Hz
 * for accepted settings, dt from 1 ns to 2^64 ns when the gap check is off).
 *
 * qfi_fx_uf: value = m 2^e with m in [2^31, 2^32) (32 significant bits) or
 * m = 0 (the value 0). Products keep the top 32 bits of the 64-bit product
 * (relative error < 2^-31 per operation), sums align the smaller operand by
 * a right shift (< 2^-31). The reciprocal follows CMSIS-DSP arm_recip_q31:
 * the operand is already normalised (leading zeros counted by a fixed
 * 5-step binary search: no data-dependent loop, and ARMv6-M has no CLZ),
 * a 16-entry seed table on the 4 bits after the leading one (relative
 * error <= 1/32) and three Newton steps x <- x (2 - y x) (error squared per
 * step: 1e-3, 1e-6, then the Q30 rounding of the iterate: <= 1.5e-9
 * relative, measured 9.3e-10 by tests/c/test_fx_oneeuro.c), the exponent negated alongside.
 */
#ifndef QFILTER_FX_RECIP_H
#define QFILTER_FX_RECIP_H

#include "fx_inline.h"

typedef struct qfi_fx_uf {
    uint32_t m; /* [2^31, 2^32), or 0 for the value 0 */
    int32_t e;  /* value = m 2^e */
} qfi_fx_uf;

/* One step of the search below: the top `bits` bits of x all zero? Then
 * count them and shift them out (a macro: the same code as written out). */
#define QFI_FX_CLZ_STEP(x, n, bits)                                                                \
    if (((x) & (0xFFFFFFFFu << (32 - (bits)))) == 0) {                                             \
        (n) += (bits);                                                                             \
        (x) <<= (bits);                                                                            \
    }

/* Leading zeros of a nonzero uint32 by a 5-step binary search (16, 8, 4,
 * 2, 1 bits): the same five tests for every input. 32 for x = 0. */
static inline int qfi_fx_clz32(uint32_t x)
{
    if (x == 0) return 32;
    int n = 0;
    QFI_FX_CLZ_STEP(x, n, 16)
    QFI_FX_CLZ_STEP(x, n, 8)
    QFI_FX_CLZ_STEP(x, n, 4)
    QFI_FX_CLZ_STEP(x, n, 2)
    QFI_FX_CLZ_STEP(x, n, 1) /* x is not read again */
    return n;
}

/* Leading zeros of a uint64 (64 for 0): the high word first */
static inline int qfi_fx_clz64_bs(uint64_t x)
{
    const uint32_t hi = (uint32_t)(x >> 32);
    return hi ? qfi_fx_clz32(hi) : 32 + qfi_fx_clz32((uint32_t)x);
}

/* x 2^e, exactly when x has at most 32 significant bits, else truncated to
 * its top 32 (relative error < 2^-31) */
static inline qfi_fx_uf qfi_fx_uf_make(uint64_t x, int32_t e)
{
    qfi_fx_uf r = {0, 0};
    if (x == 0) return r;
    const int lz = qfi_fx_clz64_bs(x);
    if (lz >= 32) {
        r.m = (uint32_t)x << (lz - 32);
        r.e = e - (lz - 32);
    } else {
        r.m = (uint32_t)(x >> (32 - lz));
        r.e = e + (32 - lz);
    }
    return r;
}

static inline qfi_fx_uf qfi_fx_uf_mul(qfi_fx_uf a, qfi_fx_uf b)
{
    if (a.m == 0 || b.m == 0) {
        const qfi_fx_uf z = {0, 0};
        return z;
    }
    /* product in [2^62, 2^64): its top 32 bits after at most one shift */
    return qfi_fx_uf_make(qfi_fx_umul64(a.m, b.m) >> 31, a.e + b.e + 31);
}

/* a + b for non-negative a, b */
static inline qfi_fx_uf qfi_fx_uf_add(qfi_fx_uf a, qfi_fx_uf b)
{
    if (a.m == 0) return b;
    if (b.m == 0) return a;
    if (a.e < b.e) {
        const qfi_fx_uf t = a;
        a = b;
        b = t;
    }
    /* a.e - b.e computed in int64: exponents of the accepted settings are
     * far from the int32 limits, but the difference then cannot overflow */
    const int64_t d = (int64_t)a.e - b.e;
    const uint64_t small = d >= 32 ? 0u : (uint64_t)(b.m >> d);
    return qfi_fx_uf_make((uint64_t)a.m + small, a.e);
}

/* Seeds 1/y in Q1.30 for y in [1/2 + i/32, 1/2 + (i+1)/32), at the
 * interval's midpoint: round(2^30 / (1/2 + (i + 1/2)/32)) */
static const uint32_t qfi_fx_recip_seed[16] = {2082408386u, 1963413621u, 1857283155u, 1762037865u,
                                               1676084798u, 1598127366u, 1527099483u, 1462116526u,
                                               1402438301u, 1347440720u, 1296593901u, 1249445032u,
                                               1205604855u, 1164736894u, 1126548799u, 1090785345u};

/* 1/a for a > 0; 0 stays 0 (callers never pass it: 1 + r >= 1, dt >= 1 ns) */
static inline qfi_fx_uf qfi_fx_uf_recip(qfi_fx_uf a)
{
    if (a.m == 0) return a;
    const uint32_t y = a.m; /* y / 2^32 in [1/2, 1) */
    uint32_t x = qfi_fx_recip_seed[(y >> 27) & 15u];
    for (int k = 0; k < 3; k++) {
        /* y x ~ 1 in Q30 (within 3.2 %, so 2 - y x fits); Newton from
         * either side ends at or below 1/y <= 2: x fits uint32 */
        const uint32_t t = (uint32_t)(qfi_fx_umul64(y, x) >> 32);
        x = (uint32_t)(qfi_fx_umul64(x, 2u * (uint32_t)QF_FX_ONE - t) >> 30);
    }
    /* 1/(y 2^(e+32)) = x 2^-30 2^(-e-32) */
    return qfi_fx_uf_make(x, -a.e - 62);
}

/* a as Q1.30 clamped to [0, 1] (rounded to nearest) */
static inline int32_t qfi_fx_uf_to_unit_q30(qfi_fx_uf a)
{
    if (a.m == 0) return 0;
    const int32_t sh = -(a.e + 30);
    if (sh <= 0) return QF_FX_ONE; /* a >= 2^31 / 2^30 > 1 */
    if (sh >= 34) return 0;        /* a < 2^-31: rounds to 0 */
    const uint64_t v = ((uint64_t)a.m + ((uint64_t)1 << (sh - 1))) >> sh;
    return v >= (uint64_t)QF_FX_ONE ? QF_FX_ONE : (int32_t)v;
}

/* x a for |x| <= 2^32 (an int32 difference), rounded, saturated to
 * [-limit, limit] (limit < 2^62) */
static inline int64_t qfi_fx_uf_scale(int64_t x, qfi_fx_uf a, int64_t limit)
{
    if (a.m == 0 || x == 0) return 0;
    const int64_t p = x * (int64_t)(a.m >> 1); /* |p| < 2^63 */
    const int32_t e = a.e + 1;
    if (e >= 0) {
        const uint64_t mag = p < 0 ? (uint64_t)0 - (uint64_t)p : (uint64_t)p;
        if (e >= 62 || mag > ((uint64_t)limit >> e)) return p < 0 ? -limit : limit;
        return p * ((int64_t)1 << e);
    }
    if (e <= -63) return 0;
    const int64_t v = (p + ((int64_t)1 << (-e - 1))) >> -e;
    return v > limit ? limit : v < -limit ? -limit : v;
}

/* d a / 2^30 rounded to nearest, for |d| < 2^62 and a Q1.30 factor a in
 * [0, 2^30], exact: d = h 2^30 + l with 0 <= l < 2^30, so |h a| < 2^62 and
 * l a < 2^60. Rounded, not floored: the 1€ states integrate this product
 * over about 1/alpha steps, where a floor's bias of half an ulp per step
 * added up to 1.2e-5 m on positions (measured against the authors'
 * package, tests/py/test_fx_reference.py). */
static inline int64_t qfi_fx_mul_q30_64(int64_t d, int32_t a)
{
    // cppcheck-suppress shiftNegativeLHS
    const int64_t h = d >> 30;
    const int64_t l = d - h * ((int64_t)1 << 30);
    return h * a + ((l * a + ((int64_t)1 << 29)) >> 30);
}

/* |v| of an int64 vector with frac fractional bits, as a qfi_fx_uf: the
 * components brought below 2^31 by one shift (squares < 2^62, their sum <
 * 2^64), then sqrt(n) = n / sqrt(n) by qfi_fx_rsqrt (relative error
 * <= 5e-9 + 2^-30) */
static inline qfi_fx_uf qfi_fx_uf_norm3(const int64_t v[3], int frac)
{
    uint64_t a[3], m = 0;
    for (int c = 0; c < 3; c++) {
        a[c] = v[c] < 0 ? (uint64_t)0 - (uint64_t)v[c] : (uint64_t)v[c];
        m |= a[c];
    }
    if (m == 0) {
        const qfi_fx_uf z = {0, 0};
        return z;
    }
    int s = 33 - qfi_fx_clz64_bs(m); /* bit length - 31 */
    if (s < 0) s = 0;
    s += s & 1; /* even, so the squared norm keeps an even frac */
    uint64_t n2 = 0;
    for (int c = 0; c < 3; c++) {
        const uint32_t x = (uint32_t)(a[c] >> s);
        n2 += qfi_fx_umul64(x, x);
    }
    if (n2 == 0) {
        const qfi_fx_uf z = {0, 0};
        return z;
    }
    const int f2 = 2 * (frac - s); /* n2 has f2 fractional bits */
    int e;
    const int32_t r = qfi_fx_rsqrt(n2, f2, &e); /* 1/sqrt = r 2^-30 2^e */
    return qfi_fx_uf_mul(qfi_fx_uf_make(n2, -f2), qfi_fx_uf_make((uint32_t)r, e - 30));
}

#endif
