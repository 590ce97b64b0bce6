/* SPDX-License-Identifier: MIT */
/* The fixed-point 1€ filter (qfilter/fx_oneeuro.h) and its reciprocal
 * kernel (src/fx_recip.h): the kernels against double precision, the
 * filter against the float build, and the extremes (β huge, dt of 1 ns,
 * gaps of centuries with the gap check off, near-pi steps, positions at the
 * edge of Q11.20), run under UBSan by make test-asan. */
#include <string.h>

#include "fx_testutil.h"

#include "fx_recip.h"

static double uf_value(qfi_fx_uf a) { return ldexp((double)a.m, a.e); }

static void test_clz_binary_search(void **state)
{
    (void)state;
    assert_int_equal(qfi_fx_clz32(0), 32);
    assert_int_equal(qfi_fx_clz64_bs(0), 64);
    uint64_t st = 5;
    for (int b = 0; b < 64; b++) {
        const uint64_t one = (uint64_t)1 << b;
        assert_int_equal(qfi_fx_clz64_bs(one), 63 - b);
        const uint64_t r = one | ((uint64_t)(tu_rand(&st) * 9007199254740992.0) & (one - 1));
        assert_int_equal(qfi_fx_clz64_bs(r), __builtin_clzll(r));
        if (b < 32) assert_int_equal(qfi_fx_clz32((uint32_t)r), __builtin_clz((uint32_t)r));
    }
}

/* 1/x over the whole mantissa range and exponents far apart, against
 * double: relative error <= 1.5e-9 (the seed + three Newton steps, then the
 * Q30 rounding of the iterate) */
static void test_reciprocal_against_double(void **state)
{
    (void)state;
    uint64_t st = 11;
    double worst = 0;
    for (int i = 0; i < 200000; i++) {
        const uint64_t x = (uint64_t)(tu_rand(&st) * 4294967296.0) | 1u;
        const int e = (int)(tu_rand(&st) * 400.0) - 200;
        const qfi_fx_uf a = qfi_fx_uf_make(x, e);
        assert_true(a.m >= 2147483648u);
        const double want = 1.0 / ldexp((double)x, e);
        const double got = uf_value(qfi_fx_uf_recip(a));
        worst = fmax(worst, fabs(got / want - 1.0));
    }
    /* every seed interval's end points */
    for (uint32_t k = 0; k <= 16; k++) {
        const uint64_t x = k == 16 ? 4294967295u : 2147483648u + k * 134217728u;
        const double got = uf_value(qfi_fx_uf_recip(qfi_fx_uf_make(x, 0)));
        worst = fmax(worst, fabs(got * (double)x - 1.0));
    }
    print_message("reciprocal: max relative error %.2e\n", worst);
    assert_true(worst <= 1.5e-9);
    const qfi_fx_uf zero = {0, 0};
    assert_int_equal(qfi_fx_uf_recip(zero).m, 0);
}

/* products, sums, conversions and the norm against double */
static void test_mantissa_exponent_arithmetic(void **state)
{
    (void)state;
    uint64_t st = 13;
    double w_mul = 0, w_add = 0, w_norm = 0;
    for (int i = 0; i < 100000; i++) {
        const uint64_t x = (uint64_t)(tu_rand(&st) * 18446744073709549568.0) | 1u;
        const uint64_t y = (uint64_t)(tu_rand(&st) * 4294967296.0) | 1u;
        const int ex = (int)(tu_rand(&st) * 120.0) - 60, ey = (int)(tu_rand(&st) * 120.0) - 60;
        const qfi_fx_uf a = qfi_fx_uf_make(x, ex), b = qfi_fx_uf_make(y, ey);
        const double da = ldexp((double)x, ex), db = ldexp((double)y, ey);
        w_mul = fmax(w_mul, fabs(uf_value(qfi_fx_uf_mul(a, b)) / (da * db) - 1.0));
        w_add = fmax(w_add, fabs(uf_value(qfi_fx_uf_add(a, b)) / (da + db) - 1.0));
        int64_t v[3];
        double n2 = 0;
        const double scale = ldexp(1.0, (int)(tu_rand(&st) * 62.0));
        for (int c = 0; c < 3; c++) {
            v[c] = (int64_t)((2.0 * tu_rand(&st) - 1.0) * scale);
            n2 += (double)v[c] * (double)v[c];
        }
        if (n2 > 0)
            w_norm =
                fmax(w_norm, fabs(uf_value(qfi_fx_uf_norm3(v, 20)) / (sqrt(n2) / 1048576.0) - 1.0));
    }
    print_message("mul %.2e, add %.2e, norm %.2e relative\n", w_mul, w_add, w_norm);
    assert_true(w_mul <= 1.5e-9); /* two truncations to 32 bits: < 2^-30 */
    assert_true(w_add <= 1.5e-9);
    assert_true(w_norm <= 1.5e-8); /* 31-bit components, rsqrt <= 5e-9 */
    /* the unit conversion: 1 -> 2^30, beyond 1 clamped, tiny -> 0 */
    const qfi_fx_uf one = {1u << 31, -31}, big = {1u << 31, 40}, tiny = {1u << 31, -70};
    assert_int_equal(qfi_fx_uf_to_unit_q30(one), QF_FX_ONE);
    assert_int_equal(qfi_fx_uf_to_unit_q30(big), QF_FX_ONE);
    assert_int_equal(qfi_fx_uf_to_unit_q30(tiny), 0);
    /* the saturating scale */
    assert_true(qfi_fx_uf_scale(-((int64_t)1 << 32), big, (int64_t)1 << 61) == -((int64_t)1 << 61));
    assert_true(qfi_fx_uf_scale(12345, tiny, (int64_t)1 << 61) == 0);
    assert_true(qfi_fx_uf_scale(-3, one, 100) == -3);
    /* the int64 x Q30 product, rounded to nearest (3.5 -> 4, -3.5 -> -3) */
    assert_true(qfi_fx_mul_q30_64(-((int64_t)1 << 61), QF_FX_ONE) == -((int64_t)1 << 61));
    assert_true(qfi_fx_mul_q30_64(((int64_t)1 << 61) + 7, QF_FX_ONE / 2) == ((int64_t)1 << 60) + 4);
    assert_true(qfi_fx_mul_q30_64(-7, QF_FX_ONE / 2) == -3);
    assert_true(qfi_fx_mul_q30_64(-8, QF_FX_ONE / 4) == -2);
}

/* a fast noisy wobble with jittered times, positions missing now and then,
 * and a gap at sample 1500 (reset_gap, restart) */
static qf_sample wobble_with_gap(int i, uint64_t *st, const void *arg)
{
    (void)arg;
    qf_sample s = tu_wobble(i, st, 2.0, 0.02, 1, 11);
    if (i == 1500) s.t_ns += 400000000;
    if (i >= 1500) s.t_ns += 400000000;
    return s;
}

/* The float build rounds to float32 (~1e-7 per operation): the difference
 * is its error. */
static void test_matches_float(void **state)
{
    (void)state;
    const char *texts[] = {
        "oneeuro",
        "oneeuro min_cutoff=0.5 beta=0.3 d_cutoff=2 beta_position=10",
        "oneeuro min_cutoff=5 beta=300 d_cutoff=0.5 beta_position=5000 predict=2 trace=5",
    };
    for (unsigned k = 0; k < sizeof texts / sizeof texts[0]; k++) {
        const tu_fx_diff d = tu_fx_vs_float(texts[k], 3000, wobble_with_gap, NULL);
        assert_true(d.angle <= 4e-6);
        assert_true(d.position <= 1e-5);
    }
}

/* alpha at its ends: β huge -> alpha = 1 (the output is the input), a
 * tiny cutoff without β -> alpha ~ 0 (the output stays at the start) */
static void test_alpha_limits(void **state)
{
    (void)state;
    static qf_fx_chain fx;
    qf_config c = tu_config("oneeuro min_cutoff=1e30 d_cutoff=1e30 beta=3e38 beta_position=3e38");
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_OK);
    uint64_t st = 1;
    for (int i = 0; i < 200; i++) {
        qf_sample s = tu_wobble(i, &st, 3.0, 0.05, 1, 11);
        qf_pose o;
        qf_status r = qf_fx_chain_step_float(&fx, &s, &o);
        assert_int_equal(r, QF_OK);
        qf_quat q = s.q;
        assert_true(tu_angle(q, o.q) < 2e-7);
        if (s.flags) assert_true(fabsf(o.p.x - s.p.x) < 2e-6f);
    }
    c = tu_config("oneeuro min_cutoff=1e-30 d_cutoff=1e-30 beta=0 beta_position=0");
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_OK);
    st = 1;
    qf_pose first;
    for (int i = 0; i < 200; i++) {
        qf_sample s = tu_wobble(i, &st, 3.0, 0.05, 1, 11);
        qf_pose o;
        assert_int_equal(qf_fx_chain_step_float(&fx, &s, &o), QF_OK);
        if (i == 0) first = o;
        assert_true(tu_angle(first.q, o.q) < 1e-6);
        assert_true(fabsf(o.p.x - first.p.x) < 1e-6f);
    }
}

/* dt of 1 ns with near-pi steps (ω up to 3e9 rad/s), gaps of 2^62 ns with
 * the gap check off, timestamps at the int64 ends, positions jumping
 * across the whole Q11.20 range: statuses as the float build's, outputs
 * unit and finite, positions inside the range, no sanitizer report. */
static void test_extremes(void **state)
{
    (void)state;
    const char *texts[] = {
        "oneeuro max_jump=3.14159 max_gap_ms=0",
        "oneeuro beta=3e38 beta_position=3e38 max_jump=3.14159 max_gap_ms=0",
        "oneeuro min_cutoff=1e30 d_cutoff=1e-30 beta=1e20 max_jump=3.14159 max_gap_ms=0",
        "oneeuro min_cutoff=1e-30 d_cutoff=1e30 beta=0 max_jump=3.14159 max_gap_ms=0",
    };
    static qf_chain fl;
    static qf_fx_chain fx;
    for (unsigned k = 0; k < sizeof texts / sizeof texts[0]; k++) {
        qf_config c = tu_config(texts[k]);
        assert_int_equal(qf_chain_init(&fl, &c), QF_OK);
        assert_int_equal(qf_fx_chain_init(&fx, &c), QF_OK);
        uint64_t st = 9;
        qf_quat q = {1, 0, 0, 0};
        int64_t t = INT64_MIN + 5;
        for (int i = 0; i < 600; i++) {
            const double a = i % 5 == 0 ? 3.14159265358979 : 3.1398;
            qf_quat step = tu_axis_angle(1.0, tu_rand(&st), 0.3, i % 3 ? a : 1e-7);
            qf_quat r = tu_mul(q, step);
            const double n = tu_quat_norm(r);
            q = (qf_quat){(float)(r.w / n), (float)(r.x / n), (float)(r.y / n), (float)(r.z / n)};
            /* 1 ns apart mostly, three times 2^62 ns (the gap check is
             * off): from near INT64_MIN to beyond 2^62 */
            t += i % 50 == 49 && i < 150 ? ((int64_t)1 << 62) : 1;
            qf_sample s = tu_sample(t, q);
            if (tu_rand(&st) < 0.5) s.q = (qf_quat){-q.w, -q.x, -q.y, -q.z};
            s.flags = QF_SAMPLE_POSITION;
            s.p = (qf_vec3){(float)(2047.9 * ((i & 1) ? 1 : -1)), 2047.9f, -2047.9f};
            if (i % 13 == 0) s.t_ns = t - 1; /* backwards: reject_time */
            qf_pose pa, pb;
            const qf_status sa = qf_chain_step(&fl, &s, &pa);
            const qf_status sb = qf_fx_chain_step_float(&fx, &s, &pb);
            assert_int_equal(sa, sb);
            assert_pose_finite(&pb);
            assert_true(fabs(tu_quat_norm(pb.q) - 1.0) < 1e-6);
            assert_true(fabsf(pb.p.x) <= 2048.0f && pb.p.y > 0.0f && pb.p.z < 0.0f);
        }
        assert_true(t > INT64_MAX - ((int64_t)1 << 62));
    }
}

static void test_family_api(void **state)
{
    (void)state;
    qf_fx_oneeuro f;
    assert_int_equal(qf_fx_oneeuro_init(&f, NULL), QF_OK);
    assert_int_equal(qf_fx_oneeuro_init(NULL, NULL), QF_ERR_NULL);
    qf_fx_oneeuro_settings s = qf_fx_oneeuro_defaults;
    assert_int_equal(qf_fx_oneeuro_set(&s, "beta", "-1"), QF_ERR_PARAM);
    assert_int_equal(qf_fx_oneeuro_set(&s, "nonsense", "1"), QF_ERR_PARAM);
    assert_int_equal(qf_fx_oneeuro_set(&s, "min_cutoff", "2"), QF_OK);
    s.d_cutoff_hz = 0.0f;
    assert_int_equal(qf_fx_oneeuro_init(&f, &s), QF_ERR_PARAM);
    s.d_cutoff_hz = 1.0f;
    assert_int_equal(qf_fx_oneeuro_init(&f, &s), QF_OK);
    qf_fx_sample in = {10, {1 << 30, 0, 0, 0}, {0, 0, 0}, 0};
    qf_fx_pose o;
    assert_int_equal(qf_fx_oneeuro_step(&f, NULL, &o), QF_ERR_NULL);
    assert_int_equal(qf_fx_oneeuro_step(&f, &in, &o), QF_OK);
    in.q.w = 0;
    assert_int_equal(qf_fx_oneeuro_step(&f, &in, &o), QF_REJECT_ZERO);
    assert_int_equal(o.q.w, 1 << 30);
    /* the state after reset equals a fresh init */
    qf_fx_oneeuro g;
    assert_int_equal(qf_fx_oneeuro_init(&g, &s), QF_OK);
    qf_fx_oneeuro_reset(&f);
    assert_memory_equal(f.omega_hat, g.omega_hat, sizeof f.omega_hat);
    assert_memory_equal(&f.last, &g.last, sizeof f.last);
    qf_config c = tu_config("oneeuro");
    assert_int_equal(qf_fx_family_supported(c.family), 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_clz_binary_search),
        cmocka_unit_test(test_reciprocal_against_double),
        cmocka_unit_test(test_mantissa_exponent_arithmetic),
        cmocka_unit_test(test_matches_float),
        cmocka_unit_test(test_alpha_limits),
        cmocka_unit_test(test_extremes),
        cmocka_unit_test(test_family_api),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
