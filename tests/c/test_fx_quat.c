/* SPDX-License-Identifier: MIT */
/* Fixed-point quaternion kernels and conversions (include/qfilter/fx.h)
 * against double precision, over the whole range and at the extremes. */
#include "testutil.h"

#include "fx_inline.h" /* the internal split-product kernels */
#include "qfilter/fx.h"
#include "qfilter/fx_guard.h"

#define Q30 1073741824.0
#define Q28 268435456.0
#define PI  3.14159265358979323846

static qf_fx_quat fxq(double w, double x, double y, double z)
{
    qf_fx_quat q = {(int32_t)lrint(w * Q30), (int32_t)lrint(x * Q30), (int32_t)lrint(y * Q30),
                    (int32_t)lrint(z * Q30)};
    return q;
}

static void unit_random(uint64_t *st, double q[4])
{
    double n = 0;
    for (int k = 0; k < 4; k++) {
        q[k] = 2.0 * tu_rand(st) - 1.0;
        n += q[k] * q[k];
    }
    n = sqrt(n);
    for (int k = 0; k < 4; k++)
        q[k] /= n;
}

static double fx_comp(int32_t c) { return c / Q30; }

static void test_wire_and_float_conversions(void **state)
{
    (void)state;
    const int16_t w16[4] = {16384, -16384, 32767, -32768};
    qf_fx_quat q = qf_fx_quat_from_wire16(w16);
    assert_int_equal(q.w, 1 << 30);
    assert_int_equal(q.x, -(1 << 30));
    assert_int_equal(q.y, 32767 * 65536);
    assert_int_equal(q.z, INT32_MIN);
    int16_t back[4];
    qf_fx_quat_to_wire16(q, back);
    for (int k = 0; k < 4; k++)
        assert_int_equal(back[k], w16[k]);
    const int32_t w32[4] = {1 << 30, 5, -7, INT32_MAX};
    q = qf_fx_quat_from_wire32(w32);
    assert_int_equal(q.x, 5);
    assert_int_equal(q.z, INT32_MAX);
    qf_fx_quat_to_wire16(q, back); /* rounds, saturates at the int16 range */
    assert_int_equal(back[0], 16384);
    assert_int_equal(back[3], 32767);

    qf_fx_quat f;
    assert_int_equal(qf_fx_quat_from_float((qf_quat){1.0f, 0.0f, 0.0f, 0.0f}, &f), QF_OK);
    assert_int_equal(f.w, 1 << 30);
    assert_int_equal(qf_fx_quat_from_float((qf_quat){NAN, 0, 0, 0}, &f), QF_REJECT_NONFINITE);
    assert_int_equal(qf_fx_quat_from_float((qf_quat){INFINITY, 0, 0, 0}, &f), QF_REJECT_NONFINITE);
    assert_int_equal(qf_fx_quat_from_float((qf_quat){2.0f, 0, 0, 0}, &f), QF_REJECT_NONUNIT);
    assert_int_equal(qf_fx_quat_from_float((qf_quat){1e30f, 0, 0, 0}, &f), QF_REJECT_NONUNIT);
    qf_quat r = qf_fx_quat_to_float(fxq(0.5, -0.5, 0.25, 0.125));
    assert_true(r.w == 0.5f && r.x == -0.5f && r.y == 0.25f && r.z == 0.125f);

    qf_sample s = tu_sample(5, (qf_quat){1, 0, 0, 0});
    s.flags = QF_SAMPLE_POSITION;
    s.p = (qf_vec3){2047.0f, -2047.0f, 1e-3f};
    qf_fx_sample fs;
    assert_int_equal(qf_fx_sample_from_float(&s, &fs), QF_OK);
    assert_int_equal(fs.p.x, 2047 << 20);
    assert_int_equal(fs.p.z, 1049); /* 1 mm, rounded */
    s.p.x = 2048.0f;                /* not representable in Q11.20: rejected, not wrapped */
    assert_int_equal(qf_fx_sample_from_float(&s, &fs), QF_REJECT_NONFINITE);
    s.p.x = NAN;
    assert_int_equal(qf_fx_sample_from_float(&s, &fs), QF_REJECT_NONFINITE);
    s.flags = 0; /* a position that is not flagged is not looked at */
    assert_int_equal(qf_fx_sample_from_float(&s, &fs), QF_OK);

    qf_fx_vec3 v = qf_fx_vec3_from_float((qf_vec3){9.0f, -9.0f, NAN});
    assert_int_equal(v.x, INT32_MAX);
    assert_int_equal(v.y, INT32_MIN);
    assert_int_equal(v.z, 0);
}

static void test_mul_between_against_double(void **state)
{
    (void)state;
    uint64_t st = 1;
    double worst = 0;
    for (int i = 0; i < 20000; i++) {
        double a[4], b[4];
        unit_random(&st, a);
        unit_random(&st, b);
        qf_fx_quat fa = fxq(a[0], a[1], a[2], a[3]), fb = fxq(b[0], b[1], b[2], b[3]);
        qf_fx_quat m = qf_fx_quat_mul(fa, fb);
        double A[4] = {fx_comp(fa.w), fx_comp(fa.x), fx_comp(fa.y), fx_comp(fa.z)};
        double B[4] = {fx_comp(fb.w), fx_comp(fb.x), fx_comp(fb.y), fx_comp(fb.z)};
        double ref[4] = {A[0] * B[0] - A[1] * B[1] - A[2] * B[2] - A[3] * B[3],
                         A[0] * B[1] + A[1] * B[0] + A[2] * B[3] - A[3] * B[2],
                         A[0] * B[2] - A[1] * B[3] + A[2] * B[0] + A[3] * B[1],
                         A[0] * B[3] + A[1] * B[2] - A[2] * B[1] + A[3] * B[0]};
        double got[4] = {fx_comp(m.w), fx_comp(m.x), fx_comp(m.y), fx_comp(m.z)};
        for (int k = 0; k < 4; k++)
            worst = fmax(worst, fabs(got[k] - ref[k]));
        qf_fx_quat bt = qf_fx_quat_between(fa, fb); /* conj(a) b */
        double refb = A[0] * B[0] + A[1] * B[1] + A[2] * B[2] + A[3] * B[3];
        worst = fmax(worst, fabs(fx_comp(bt.w) - refb));
    }
    assert_true(worst <= 2.0 / Q30);
    /* the extremes of int32: saturates, no overflow (UBSan) */
    qf_fx_quat big = {INT32_MIN, INT32_MIN, INT32_MIN, INT32_MIN};
    qf_fx_quat m = qf_fx_quat_mul(big, big);
    assert_int_equal(m.w, INT32_MIN); /* 4 - 12 = -8: saturated */
    assert_int_equal(m.x, INT32_MAX);
    qf_fx_quat bt = qf_fx_quat_between(big, big);
    assert_int_equal(bt.w, INT32_MAX);
}

static void test_normalise(void **state)
{
    (void)state;
    uint64_t st = 7;
    for (int i = 0; i < 20000; i++) {
        double u[4];
        unit_random(&st, u);
        /* magnitudes from 1e-6 to just below the Q1.30 range */
        double scale = i % 2 ? 1e-6 * pow(1e6, tu_rand(&st)) : 0.5 + 1.49 * tu_rand(&st);
        qf_fx_quat q = fxq(u[0] * scale, u[1] * scale, u[2] * scale, u[3] * scale);
        double n = sqrt(pow(fx_comp(q.w), 2) + pow(fx_comp(q.x), 2) + pow(fx_comp(q.y), 2) +
                        pow(fx_comp(q.z), 2));
        qf_fx_quat r;
        if (n < 1.0001e-6) continue;
        assert_int_equal(qf_fx_quat_normalise(q, &r), 1);
        const int32_t c[4] = {q.w, q.x, q.y, q.z}, o[4] = {r.w, r.x, r.y, r.z};
        for (int k = 0; k < 4; k++)
            assert_true(fabs(fx_comp(o[k]) - fx_comp(c[k]) / n) <= 4.0 / Q30);
    }
    qf_fx_quat r = QF_FX_QUAT_IDENTITY;
    qf_fx_quat tiny = {1000, 0, 0, 0}; /* 9.3e-7 < 1e-6 */
    assert_int_equal(qf_fx_quat_normalise(tiny, &r), 0);
    assert_int_equal(r.w, 1 << 30); /* untouched */
    qf_fx_quat zero = {0, 0, 0, 0};
    assert_int_equal(qf_fx_quat_normalise(zero, &r), 0);
    qf_fx_quat big = {INT32_MIN, INT32_MAX, INT32_MIN, INT32_MAX};
    assert_int_equal(qf_fx_quat_normalise(big, &r), 1);
    assert_true(fabs(fx_comp(r.w) + 0.5) <= 4.0 / Q30);
}

/* log over the whole sphere: random, near the identity, near pi (w ~ 0),
 * exactly the 180-degree flip (w = 0), w < 0 (the short arc is taken) */
static void test_log_whole_range(void **state)
{
    (void)state;
    uint64_t st = 3;
    double worst = 0;
    for (int i = 0; i < 60000; i++) {
        double u[4];
        unit_random(&st, u);
        const int kind = i % 4;
        if (kind == 1) { /* tiny angles down to 1e-9 */
            double a = 1e-9 * pow(1e8, tu_rand(&st));
            double n = sqrt(u[1] * u[1] + u[2] * u[2] + u[3] * u[3]);
            u[0] = cos(a / 2);
            for (int k = 1; k < 4; k++)
                u[k] *= sin(a / 2) / n;
        } else if (kind == 2) { /* near pi: w within 1e-3 of 0, either sign */
            double n = sqrt(u[1] * u[1] + u[2] * u[2] + u[3] * u[3]);
            u[0] = (2.0 * tu_rand(&st) - 1.0) * 1e-3;
            for (int k = 1; k < 4; k++)
                u[k] *= sqrt(1 - u[0] * u[0]) / n;
        }
        qf_fx_quat q = fxq(u[0], u[1], u[2], u[3]);
        qf_fx_vec3 l = qf_fx_quat_log(q);
        double Q[4] = {fx_comp(q.w), fx_comp(q.x), fx_comp(q.y), fx_comp(q.z)};
        double n = sqrt(Q[0] * Q[0] + Q[1] * Q[1] + Q[2] * Q[2] + Q[3] * Q[3]);
        double sg = Q[0] < 0 ? -1 : 1;
        double s = sqrt(Q[1] * Q[1] + Q[2] * Q[2] + Q[3] * Q[3]);
        double k = s > 0 ? atan2(s, sg * Q[0]) / s : 1.0 / n;
        double got[3] = {l.x / Q28, l.y / Q28, l.z / Q28};
        for (int c = 0; c < 3; c++)
            worst = fmax(worst, fabs(got[c] - sg * Q[c + 1] * k));
    }
    print_message("log error: %.2g rad\n", worst);
    assert_true(worst <= 2e-8);
    /* exact 180-degree rotation: |log| = pi/2 */
    qf_fx_vec3 l = qf_fx_quat_log(fxq(0, 0, 1, 0));
    assert_true(fabs(l.y / Q28 - PI / 2) <= 1e-8);
    assert_int_equal(l.x, 0);
    /* identity and -identity: zero */
    l = qf_fx_quat_log(fxq(-1, 0, 0, 0));
    assert_true(l.x == 0 && l.y == 0 && l.z == 0);
    /* extreme int32 input, not unit: normalised first, no overflow */
    qf_fx_quat big = {INT32_MIN, INT32_MIN, INT32_MAX, INT32_MIN};
    l = qf_fx_quat_log(big);
    /* (-1,-1,1,-1)/2 ~ (1,1,-1,1)/2: half angle pi/3 about (1,-1,1)/sqrt 3 */
    assert_true(fabs(l.y / Q28 + PI / (3 * sqrt(3.0))) <= 1e-8);
}

/* largest component error of exp(tau v) against double precision */
static double exp_error(qf_fx_vec3 v, double tau, qf_fx_quat e)
{
    double V[3] = {v.x / Q28 * tau, v.y / Q28 * tau, v.z / Q28 * tau};
    double a = sqrt(V[0] * V[0] + V[1] * V[1] + V[2] * V[2]);
    double sc = a > 0 ? sin(a) / a : 1.0;
    double err = fabs(fx_comp(e.w) - cos(a));
    err = fmax(err, fabs(fx_comp(e.x) - V[0] * sc));
    err = fmax(err, fabs(fx_comp(e.y) - V[1] * sc));
    return fmax(err, fabs(fx_comp(e.z) - V[2] * sc));
}

static void exp_check(qf_fx_vec3 v, double tau, qf_fx_quat e, double tol)
{
    assert_true(exp_error(v, tau, e) <= tol);
}

static void test_exp_whole_range(void **state)
{
    (void)state;
    uint64_t st = 11;
    double small = 0, large = 0, scaled = 0;
    for (int i = 0; i < 60000; i++) {
        double u[3] = {2 * tu_rand(&st) - 1, 2 * tu_rand(&st) - 1, 2 * tu_rand(&st) - 1};
        double r = i % 3 == 0   ? 7.99 * tu_rand(&st)
                   : i % 3 == 1 ? 1e-6 * tu_rand(&st)
                                : tu_rand(&st);
        qf_fx_vec3 v = {(int32_t)lrint(u[0] * r * Q28), (int32_t)lrint(u[1] * r * Q28),
                        (int32_t)lrint(u[2] * r * Q28)};
        double n = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) * r;
        double e = exp_error(v, 1.0, qf_fx_quat_exp(v));
        if (n <= 0.78)
            small = fmax(small, e);
        else
            large = fmax(large, e);
        /* tau up to 127 samples: angles to ~1750 rad, reduced in int64;
         * relative to the angle, since v itself is quantised to 2^-28 */
        int32_t tau = (int32_t)(tu_rand(&st) * 127.0 * 16777216.0);
        e = exp_error(v, tau / 16777216.0, qf_fx_quat_exp_scaled(v, tau));
        scaled = fmax(scaled, e / fmax(1.0, n * tau / 16777216.0));
    }
    print_message("exp error: |v| <= pi/4 %.2g, beyond %.2g, scaled (per rad) %.2g\n", small, large,
                  scaled);
    assert_true(small <= 4e-9);
    assert_true(large <= 2e-8);
    assert_true(scaled <= 1e-8);
    /* the corners of the Q3.28 cube (|v| = 8 sqrt 3) */
    qf_fx_vec3 c = {INT32_MAX, INT32_MIN, INT32_MAX};
    exp_check(c, 1.0, qf_fx_quat_exp(c), 2e-8);
    const double tau_max = INT32_MAX / 16777216.0, theta_max = tau_max * 8.0 * sqrt(3.0);
    exp_check(c, tau_max, qf_fx_quat_exp_scaled(c, INT32_MAX), 1e-8 * theta_max);
    qf_fx_quat e = qf_fx_quat_exp_scaled(c, -5); /* negative tau: identity */
    assert_int_equal(e.w, 1 << 30);
    qf_fx_vec3 z = {0, 0, 0};
    e = qf_fx_quat_exp(z);
    assert_int_equal(e.w, 1 << 30);
    assert_int_equal(e.x, 0);
}

static void test_log_exp_roundtrip(void **state)
{
    (void)state;
    uint64_t st = 5;
    for (int i = 0; i < 20000; i++) {
        double u[4];
        unit_random(&st, u);
        qf_fx_quat q = fxq(u[0], u[1], u[2], u[3]);
        qf_fx_quat r = qf_fx_quat_exp(qf_fx_quat_log(q));
        /* exp(log q) is q or -q (the short arc): angle from the difference */
        double sg = fx_comp(q.w) * fx_comp(r.w) + fx_comp(q.x) * fx_comp(r.x) +
                                fx_comp(q.y) * fx_comp(r.y) + fx_comp(q.z) * fx_comp(r.z) <
                            0
                        ? -1.0
                        : 1.0;
        double dw = fx_comp(q.w) - sg * fx_comp(r.w), dx = fx_comp(q.x) - sg * fx_comp(r.x);
        double dy = fx_comp(q.y) - sg * fx_comp(r.y), dz = fx_comp(q.z) - sg * fx_comp(r.z);
        /* log errs by up to 6e-9 per component (measured), which moves the
         * rotation by 2 sqrt 3 x 6e-9 = 2.1e-8; exp adds its 4e-9 */
        assert_true(4.0 * asin(0.5 * sqrt(dw * dw + dx * dx + dy * dy + dz * dz)) <= 3e-8);
    }
}

/* The split products (src/fx_inline.h) against exact integer products:
 * the error bounds their comments state, over random operands within
 * each one's preconditions and at the corners. */
static void test_split_products(void **state)
{
    (void)state;
    uint64_t st = 21;
    double e_sp = 0, e_rn = 0, e_rn1 = 0, e_sp4 = 0;
    for (int i = 0; i < 200000; i++) {
        /* unit-range operands (|a|, |b| <= 1 + 2^-20 in Q1.30), corners included */
        int32_t a = (int32_t)lrint((2 * tu_rand(&st) - 1) * Q30);
        int32_t b = (int32_t)lrint((2 * tu_rand(&st) - 1) * Q30);
        if (i % 7 == 0) a = i % 2 ? (1 << 30) : -(1 << 30);
        if (i % 11 == 0) b = i % 3 ? 0xFFFF : -0x8000;
        const qfi_fx_sp as = qfi_fx_split(a), bs = qfi_fx_split(b);
        assert_true((int64_t)as.h * 65536 + as.l == a && as.l >= -32768 && as.l < 32768);
        const double exact = (double)a * (double)b / Q30; /* in ulp of Q1.30 */
        e_sp = fmax(e_sp, fabs(qfi_fx_mulsp(as, bs, 30) - exact));
        e_rn = fmax(e_rn, fabs(qfi_fx_mulsp_rn(as, bs, 30) - exact));
        e_rn1 = fmax(e_rn1, fabs(qfi_fx_mulsp_rn1(as, bs, 30) - exact));
        e_sp4 = fmax(e_sp4, fabs(qfi_fx_mulsp4(as, bs, 30) - exact));
    }
    print_message("split products, ulp: mulsp %.2f rn %.2f rn1 %.2f sp4 %.2f\n", e_sp, e_rn, e_rn1,
                  e_sp4);
    assert_true(e_sp < 2.0 + 1.0); /* two floors and the dropped al bl (<= 1 ulp) */
    assert_true(e_rn < 1.0 + 1.0); /* two roundings and al bl */
    assert_true(e_rn1 < 1.5);      /* one rounding, al bl */
    assert_true(e_sp4 <= 1.0);     /* one rounding, al bl included */
    const qfi_fx_sp z = qfi_fx_split(0), one = qfi_fx_split(1 << 30);
    assert_int_equal(qfi_fx_mulsp_rn(z, one, 30), 0); /* zero stays zero */
    assert_int_equal(qfi_fx_mulsp_rn1(one, z, 30), 0);
    assert_int_equal(qfi_fx_mulsp4(one, one, 30), 1 << 30);
}

/* The exact two-MULS position sums for taps with zero low halves against
 * the int64 sum of exact products, over the whole int32 range of positions
 * and taps up to sum |t| = 3.99. */
static void test_tap_sums_t16_exact(void **state)
{
    (void)state;
    uint64_t st = 23;
    for (int i = 0; i < 20000; i++) {
        const int n = 1 + (int)(tu_rand(&st) * 9);
        int32_t t[9];
        qf_fx_pos x[9];
        double budget = 3.99;
        for (int k = 0; k < n; k++) {
            /* multiples of 2^-14 (zero low halves in Q1.30), |t| < 2 */
            double v = (2 * tu_rand(&st) - 1) * fmin(1.999, budget);
            t[k] = (int32_t)lrint(v * 16384.0) * 65536;
            budget -= fabs(t[k] / Q30);
            const int32_t corner[4] = {INT32_MAX, INT32_MIN, INT32_MAX - 32767, -32768};
            x[k].x =
                i % 5 == 0 ? corner[k % 4] : (int32_t)(tu_rand(&st) * 4294967295.0 - 2147483648.0);
            x[k].y = (int32_t)(tu_rand(&st) * 4294967295.0 - 2147483648.0);
            x[k].z = i % 7 == 0 ? corner[(k + 1) % 4] : (int32_t)((2 * tu_rand(&st) - 1) * 1e6);
        }
        assert_int_equal(qfi_fx_taps16(t, n), 1);
        int64_t sx = 0, sy = 0, sz = 0;
        for (int k = 0; k < n; k++) {
            sx += (int64_t)t[k] * x[k].x;
            sy += (int64_t)t[k] * x[k].y;
            sz += (int64_t)t[k] * x[k].z;
        }
        const qf_fx_pos r = qfi_fx_tap_sum_pos_t16(t, x, n);
        assert_int_equal(r.x, qfi_fx_sat32(sx >> 30));
        assert_int_equal(r.y, qfi_fx_sat32(sy >> 30));
        assert_int_equal(r.z, qfi_fx_sat32(sz >> 30));
    }
    const int32_t odd[2] = {1 << 30, 3};
    assert_int_equal(qfi_fx_taps16(odd, 2), 0);
}

/* The internal unit quaternion product and between (three MULS per term):
 * <= 5 ulp per component against double precision, including the
 * identity and +-1 components. */
static void test_unit_product_kernels(void **state)
{
    (void)state;
    uint64_t st = 9;
    double worst = 0;
    for (int i = 0; i < 50000; i++) {
        double a[4], b[4];
        unit_random(&st, a);
        unit_random(&st, b);
        if (i % 13 == 0) a[0] = 1, a[1] = a[2] = a[3] = 0;
        if (i % 17 == 0) b[0] = 0, b[1] = -1, b[2] = b[3] = 0;
        const qf_fx_quat fa = fxq(a[0], a[1], a[2], a[3]), fb = fxq(b[0], b[1], b[2], b[3]);
        const double A[4] = {fx_comp(fa.w), fx_comp(fa.x), fx_comp(fa.y), fx_comp(fa.z)};
        const double B[4] = {fx_comp(fb.w), fx_comp(fb.x), fx_comp(fb.y), fx_comp(fb.z)};
        const double m[4] = {A[0] * B[0] - A[1] * B[1] - A[2] * B[2] - A[3] * B[3],
                             A[0] * B[1] + A[1] * B[0] + A[2] * B[3] - A[3] * B[2],
                             A[0] * B[2] - A[1] * B[3] + A[2] * B[0] + A[3] * B[1],
                             A[0] * B[3] + A[1] * B[2] - A[2] * B[1] + A[3] * B[0]};
        const double c[4] = {A[0] * B[0] + A[1] * B[1] + A[2] * B[2] + A[3] * B[3],
                             A[0] * B[1] - A[1] * B[0] - A[2] * B[3] + A[3] * B[2],
                             A[0] * B[2] + A[1] * B[3] - A[2] * B[0] - A[3] * B[1],
                             A[0] * B[3] - A[1] * B[2] + A[2] * B[1] - A[3] * B[0]};
        const qf_fx_quat fm = qfi_fx_mul_unit(fa, fb), fc = qfi_fx_between_unit(fa, fb);
        const int32_t gm[4] = {fm.w, fm.x, fm.y, fm.z}, gc[4] = {fc.w, fc.x, fc.y, fc.z};
        for (int k = 0; k < 4; k++) {
            worst = fmax(worst, fabs(fx_comp(gm[k]) - m[k]) * Q30);
            worst = fmax(worst, fabs(fx_comp(gc[k]) - c[k]) * Q30);
        }
    }
    print_message("unit product kernels: %.2f ulp\n", worst);
    assert_true(worst <= 5.0);
}

/* exp between pi/4 and pi: the direct polynomials up to pi/2, the half
 * angle and doubling beyond (the predictor's tau |v| for tau <= 2) */
static void test_exp_up_to_pi(void **state)
{
    (void)state;
    uint64_t st = 13;
    double lo = 0, hi = 0;
    for (int i = 0; i < 60000; i++) {
        double u[3] = {2 * tu_rand(&st) - 1, 2 * tu_rand(&st) - 1, 2 * tu_rand(&st) - 1};
        const double n0 = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        const double r = (PI / 4 + (PI - PI / 4) * tu_rand(&st)) / n0;
        qf_fx_vec3 v = {(int32_t)lrint(u[0] * r * Q28), (int32_t)lrint(u[1] * r * Q28),
                        (int32_t)lrint(u[2] * r * Q28)};
        const double e = exp_error(v, 1.0, qf_fx_quat_exp(v));
        if (n0 * r <= PI / 2)
            lo = fmax(lo, e);
        else
            hi = fmax(hi, e);
    }
    /* an integer horizon scales v exactly: exp_scaled(v, 2) is exp(2 v) bit for bit */
    for (int i = 0; i < 2000; i++) {
        const qf_fx_vec3 v = {(int32_t)lrint((2 * tu_rand(&st) - 1) * 0.85 * Q28),
                              (int32_t)lrint((2 * tu_rand(&st) - 1) * 0.85 * Q28),
                              (int32_t)lrint((2 * tu_rand(&st) - 1) * 0.85 * Q28)};
        const qf_fx_vec3 v2 = {2 * v.x, 2 * v.y, 2 * v.z};
        const qf_fx_quat a = qf_fx_quat_exp_scaled(v, 2 << 24), b = qf_fx_quat_exp(v2);
        assert_true(a.w == b.w && a.x == b.x && a.y == b.y && a.z == b.z);
    }
    print_message("exp error: pi/4..pi/2 %.2g, pi/2..pi %.2g\n", lo, hi);
    assert_true(lo <= 4e-9);
    assert_true(hi <= 8e-9);
}

/* The guard's normaliser within the default tolerance (a polynomial for
 * 1/sqrt(1 + e)): unit to within 4 ulp, the direction kept. */
static void test_guard_normalises_near_unit(void **state)
{
    (void)state;
    qf_fx_guard g;
    assert_int_equal(qf_fx_guard_init(&g, NULL), QF_OK);
    uint64_t st = 17;
    double worst = 0;
    for (int i = 0; i < 20000; i++) {
        double u[4];
        unit_random(&st, u);
        const double scale = 0.9501 + 0.0998 * tu_rand(&st); /* |q| in [0.95, 1.05] */
        qf_fx_sample s = {
            1000 + i, fxq(u[0] * scale, u[1] * scale, u[2] * scale, u[3] * scale), {0, 0, 0}, 0};
        qf_fx_quat q;
        qf_fx_pos p;
        qf_fx_guard_reset(&g);
        assert_int_equal(qf_fx_guard_admit(&g, &s, &q, &p), QF_WARMUP);
        const double in[4] = {fx_comp(s.q.w), fx_comp(s.q.x), fx_comp(s.q.y), fx_comp(s.q.z)};
        const double n = sqrt(in[0] * in[0] + in[1] * in[1] + in[2] * in[2] + in[3] * in[3]);
        const int32_t o[4] = {q.w, q.x, q.y, q.z};
        for (int k = 0; k < 4; k++)
            worst = fmax(worst, fabs(fx_comp(o[k]) - in[k] / n) * Q30);
    }
    print_message("guard normalisation near unit: %.2f ulp\n", worst);
    assert_true(worst <= 4.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_wire_and_float_conversions),
        cmocka_unit_test(test_mul_between_against_double),
        cmocka_unit_test(test_normalise),
        cmocka_unit_test(test_log_whole_range),
        cmocka_unit_test(test_exp_whole_range),
        cmocka_unit_test(test_log_exp_roundtrip),
        cmocka_unit_test(test_split_products),
        cmocka_unit_test(test_tap_sums_t16_exact),
        cmocka_unit_test(test_unit_product_kernels),
        cmocka_unit_test(test_exp_up_to_pi),
        cmocka_unit_test(test_guard_normalises_near_unit),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
