/* The speed-adaptive filter (include/qfilter/adaptive.h, docs/filters.md). */
#include <math.h>
#include <string.h>

#include "testutil.h"

#define DT_NS 16666667 /* 60 Hz */

static qf_vec3 vec3(float x, float y, float z)
{
    qf_vec3 v = {x, y, z};
    return v;
}

static qf_adaptive make(const char *const *keys)
{
    qf_adaptive_settings s = qf_adaptive_defaults;
    for (int i = 0; keys && keys[i]; i += 2)
        assert_int_equal(qf_adaptive_set(&s, keys[i], keys[i + 1]), QF_OK);
    qf_adaptive f;
    assert_int_equal(qf_adaptive_init(&f, &s), QF_OK);
    return f;
}

/* Under constant angular velocity about a fixed axis the offsets are exactly
 * linear in the age, so the weighted line fit reads the sample `ahead` steps
 * in the future, for either kernel and any blend. */
static void check_constant_velocity(const char *const *keys, double ahead, double rad_per_sample)
{
    qf_adaptive f = make(keys);
    qf_pose out;
    for (int i = 0; i < 120; i++) {
        qf_sample s = tu_sample(1000 + (int64_t)i * DT_NS,
                                tu_axis_angle(0.2, -0.6, 0.77, rad_per_sample * i));
        qf_status st = qf_adaptive_step(&f, &s, &out);
        assert_int_equal(st, i == 0 ? QF_WARMUP : (i < f.window - 1 ? QF_WARMUP : QF_OK));
        if (i >= f.window) {
            qf_quat want = tu_axis_angle(0.2, -0.6, 0.77, rad_per_sample * (i + ahead));
            assert_true(tu_angle(out.q, want) < 2e-5);
        }
    }
}

static void test_constant_velocity_is_extrapolated_exactly(void **state)
{
    /* 0.1 deg/sample: below speed_lo, the slow set */
    const char *slow[] = {"ahead", "2", NULL};
    check_constant_velocity(slow, 2.0, 0.1 * 3.14159265358979323846 / 180);
    /* 5 deg/sample: above speed_hi, the fast set */
    check_constant_velocity(slow, 2.0, 5.0 * 3.14159265358979323846 / 180);
    /* 0.8 deg/sample: a blend; both sets extrapolate to the same future */
    const char *mid[] = {"slow_binomial", "6", "fast_ramp", "3", "ahead", "1.5", NULL};
    check_constant_velocity(mid, 1.5, 0.8 * 3.14159265358979323846 / 180);
    const char *none[] = {"ahead", "0", NULL};
    check_constant_velocity(none, 0.0, 1.0 * 3.14159265358979323846 / 180);
}

static void test_constant_input_is_fixed_point(void **state)
{
    qf_adaptive f = make(NULL);
    qf_quat q = tu_axis_angle(1, 2, 3, 0.7);
    qf_pose out;
    for (int i = 0; i < 100; i++) {
        qf_sample s = tu_sample((int64_t)i * DT_NS, q);
        qf_adaptive_step(&f, &s, &out);
        assert_true(tu_angle(out.q, q) < 1e-6);
    }
}

/* Below speed_lo the output is the slow set's alone: a filter whose fast
 * kernel is the slow one gives bit-identical output. */
static void test_blend_extremes(void **state)
{
    const char *a_keys[] = {"slow_ramp", "10",       "fast_ramp", "3", "speed_lo",
                            "20",        "speed_hi", "30",        NULL};
    const char *b_keys[] = {"slow_ramp", "10", "fast_ramp", "10", NULL};
    const char *c_keys[] = {"slow_ramp", "3", "fast_ramp", "3", "speed_window", "3", NULL};
    const char *d_keys[] = {"slow_ramp", "10",       "fast_ramp", "3", "speed_lo",
                            "0",         "speed_hi", "0",         NULL};
    qf_adaptive a = make(a_keys), b = make(b_keys), c = make(c_keys), d = make(d_keys);
    uint64_t rng = 9;
    for (int i = 0; i < 200; i++) {
        qf_quat n =
            tu_axis_angle(tu_rand(&rng) - 0.5, tu_rand(&rng) - 0.5, 0.3, 0.01 * tu_rand(&rng));
        qf_sample s =
            tu_sample((int64_t)i * DT_NS, qf_quat_mul(tu_axis_angle(0, 0, 1, 0.03 * i), n));
        qf_pose oa, ob, oc, od;
        qf_adaptive_step(&a, &s, &oa);
        qf_adaptive_step(&b, &s, &ob);
        qf_adaptive_step(&c, &s, &oc);
        qf_adaptive_step(&d, &s, &od);
        assert_true(tu_angle(oa.q, ob.q) < 1e-6); /* speed < 20 deg/sample: slow */
        /* speed >= 0: always fast; c has the fast kernel as its only set but a
         * shorter window, with the same weights (zero beyond 3 taps) */
        assert_true(tu_angle(oc.q, od.q) < 1e-6);
    }
}

#include "bad_samples.h"

static qf_quat wobble(int i, uint64_t *rng)
{
    double t = i / 60.0;
    qf_quat a = tu_axis_angle(0.3, 1, 0.2, 0.6 * sin(2.1 * t));
    qf_quat n = tu_axis_angle(tu_rand(rng) - 0.5, tu_rand(rng) - 0.5, tu_rand(rng) - 0.5,
                              0.01 * tu_rand(rng));
    return qf_quat_mul(a, n);
}

static void run(int n, int extra_at, bad_fn bad, qf_status expect, qf_pose *outs)
{
    qf_adaptive f;
    assert_int_equal(qf_adaptive_init(&f, NULL), QF_OK);
    uint64_t rng = 42;
    qf_sample s;
    for (int i = 0; i < n; i++) {
        s = tu_sample(5000000 + (int64_t)i * DT_NS, wobble(i, &rng));
        s.flags = QF_SAMPLE_POSITION;
        s.p = vec3(0.1f * sinf(0.05f * (float)i), 1.6f, -0.3f + 0.001f * (float)i);
        qf_adaptive_step(&f, &s, &outs[i]);
        assert_pose_finite(&outs[i]);
        if (i == extra_at) {
            qf_adaptive before = f;
            qf_sample b = bad(&s);
            qf_pose o;
            assert_int_equal(qf_adaptive_step(&f, &b, &o), expect);
            assert_memory_equal(&o, &outs[i], sizeof o);
            assert_memory_equal(&before, &f, sizeof f);
        }
    }
}

static void check_rejection_is_invisible(bad_fn bad, qf_status expect)
{
    enum { N = 200 };
    qf_pose clean[N], dirty[N];
    run(N, -1, bad, expect, clean);
    run(N, 80, bad, expect, dirty);
    assert_memory_equal(clean, dirty, sizeof clean);
}

static void test_repeated_timestamp(void **state)
{
    check_rejection_is_invisible(repeat_ts, QF_REJECT_TIME);
    check_rejection_is_invisible(repeat_identical, QF_REJECT_TIME);
}
static void test_backward_time(void **state)
{
    check_rejection_is_invisible(backwards, QF_REJECT_TIME);
}
static void test_nonfinite(void **state)
{
    check_rejection_is_invisible(nan_q, QF_REJECT_NONFINITE);
    check_rejection_is_invisible(inf_p, QF_REJECT_NONFINITE);
}
static void test_zero_nonunit_lost(void **state)
{
    check_rejection_is_invisible(zero_q, QF_REJECT_ZERO);
    check_rejection_is_invisible(nonunit_q, QF_REJECT_NONUNIT);
    check_rejection_is_invisible(lost, QF_REJECT_LOST);
}

static void test_before_first_sample(void **state)
{
    qf_adaptive f = make(NULL);
    qf_sample s = tu_sample(100, QF_QUAT_IDENTITY);
    s.q.x = NAN;
    qf_pose out;
    assert_int_equal(qf_adaptive_step(&f, &s, &out), QF_REJECT_NONFINITE);
    assert_memory_equal(&out.q, &QF_QUAT_IDENTITY, sizeof out.q);
    assert_true(out.p.x == 0.0f && out.p.y == 0.0f && out.p.z == 0.0f);
}

/* A reset restarts the history on the sample: the output is the sample and
 * the warm-up of n + 1 samples starts again; reset() forgets everything. */
static void test_resets(void **state)
{
    const char *keys[] = {"slow_ramp", "5", "fast_ramp", "2", "speed_window", "2", NULL};
    qf_adaptive f = make(keys);
    assert_int_equal(f.window, 6);
    qf_pose out;
    int64_t t = 0;
    for (int i = 0; i < 30; i++, t += DT_NS) {
        qf_sample s = tu_sample(t, tu_axis_angle(1, 0, 0, 0.02 * i));
        qf_adaptive_step(&f, &s, &out);
    }
    qf_quat far = tu_axis_angle(0, 0, 1, 2.0); /* > 90 degrees away */
    qf_sample s = tu_sample(t, far);
    assert_int_equal(qf_adaptive_step(&f, &s, &out), QF_RESET_JUMP);
    assert_true(tu_angle(out.q, far) < 1e-6);
    for (int k = 2; k <= 7; k++) {
        t += DT_NS;
        s = tu_sample(t, far);
        assert_int_equal(qf_adaptive_step(&f, &s, &out), k < 6 ? QF_WARMUP : QF_OK);
        assert_true(tu_angle(out.q, far) < 1e-6);
    }
    qf_quat near = tu_axis_angle(0, 0, 1, 2.1);
    s = tu_sample(t + 300000000, near); /* 300 ms gap */
    assert_int_equal(qf_adaptive_step(&f, &s, &out), QF_RESET_GAP);
    assert_true(tu_angle(out.q, near) < 1e-6);
    qf_adaptive_reset(&f);
    s = tu_sample(0, near); /* time may start over after reset() */
    assert_int_equal(qf_adaptive_step(&f, &s, &out), QF_WARMUP);
    assert_true(tu_angle(out.q, near) < 1e-6);
}

/* Positions moving at constant velocity are extrapolated exactly too; the
 * position history starts on the first sample carrying one. */
static void test_positions(void **state)
{
    const char *keys[] = {"ahead", "1", NULL};
    qf_adaptive f = make(keys);
    qf_pose out;
    for (int i = 0; i < 80; i++) {
        qf_sample s = tu_sample((int64_t)i * DT_NS, QF_QUAT_IDENTITY);
        if (i >= 10) {
            s.flags = QF_SAMPLE_POSITION;
            s.p = vec3(0.01f * (float)i, -0.02f * (float)i, 1.0f);
        }
        qf_adaptive_step(&f, &s, &out);
        if (i < 10) assert_true(out.p.x == 0.0f && out.p.y == 0.0f && out.p.z == 0.0f);
        if (i == 10) assert_true(fabsf(out.p.x - 0.1f) < 1e-6f); /* starts on the sample */
        if (i >= 10 + f.window) {
            assert_true(fabsf(out.p.x - 0.01f * (float)(i + 1)) < 1e-5f);
            assert_true(fabsf(out.p.y + 0.02f * (float)(i + 1)) < 1e-5f);
            assert_true(fabsf(out.p.z - 1.0f) < 1e-5f);
        }
    }
}

static void test_extremes_stay_finite(void **state)
{
    const char *keys[] = {"ahead", "64",           "slow_ramp", "32", "fast_binomial",
                          "1",     "speed_window", "1",         NULL};
    qf_adaptive f = make(keys);
    qf_pose out;
    for (int i = 0; i < 200; i++) {
        /* 80 degrees per sample, alternating axes: the log/exp wide paths */
        qf_sample s = tu_sample((int64_t)i * DT_NS, tu_axis_angle(i % 2, 1, i % 3, 1.39 * i));
        qf_adaptive_step(&f, &s, &out);
        assert_pose_finite(&out);
        assert_true(fabs(out.q.w * out.q.w + out.q.x * out.q.x + out.q.y * out.q.y +
                         out.q.z * out.q.z - 1.0) < 1e-4);
    }
}

static void test_settings(void **state)
{
    qf_adaptive f;
    assert_int_equal(qf_adaptive_init(NULL, NULL), QF_ERR_NULL);
    assert_int_equal(qf_adaptive_init(&f, NULL), QF_OK);
    assert_int_equal(f.n, 16);
    qf_adaptive_settings s = qf_adaptive_defaults;
    assert_int_equal(qf_adaptive_set(NULL, "ahead", "1"), QF_ERR_NULL);
    assert_int_equal(qf_adaptive_set(&s, "nope", "1"), QF_ERR_PARAM);
    assert_int_equal(qf_adaptive_set(&s, "ahead", "-1"), QF_ERR_PARAM);
    assert_int_equal(qf_adaptive_set(&s, "ahead", "65"), QF_ERR_PARAM);
    assert_int_equal(qf_adaptive_set(&s, "ahead", "nan"), QF_ERR_PARAM);
    assert_int_equal(qf_adaptive_set(&s, "speed_lo", "-0.1"), QF_ERR_PARAM);
    assert_int_equal(qf_adaptive_set(&s, "speed_hi", "181"), QF_ERR_PARAM);
    assert_int_equal(qf_adaptive_set(&s, "slow_ramp", "0"), QF_ERR_PARAM);
    assert_int_equal(qf_adaptive_set(&s, "slow_ramp", "33"), QF_ERR_PARAM);
    assert_int_equal(qf_adaptive_set(&s, "fast_binomial", "32"), QF_ERR_PARAM);
    assert_int_equal(qf_adaptive_set(&s, "speed_window", "0"), QF_ERR_PARAM);
    assert_int_equal(qf_adaptive_set(&s, "slow", "1,2,x"), QF_ERR_PARAM);
    assert_memory_equal(&s, &qf_adaptive_defaults, sizeof s); /* failed sets change nothing */
    assert_int_equal(qf_adaptive_set(&s, "ahead", "1.5"), QF_OK);
    assert_true(s.slow_ahead == 1.5f && s.fast_ahead == 1.5f);
    assert_int_equal(qf_adaptive_set(&s, "fast_binomial", "2"), QF_OK);
    assert_true(s.fast_length == 3 && s.fast[0] == 0.25f && s.fast[1] == 0.5f &&
                s.fast[2] == 0.25f);
    assert_int_equal(qf_adaptive_set(&s, "slow", "1,0,3"), QF_OK);
    assert_int_equal(s.slow_length, 3);
    /* cross-checks at init: the speed window exceeds the kernels, lo > hi,
     * a kernel summing to zero */
    assert_int_equal(qf_adaptive_init(&f, &s), QF_ERR_PARAM); /* window 6 > 3 taps */
    assert_int_equal(qf_adaptive_set(&s, "speed_window", "3"), QF_OK);
    assert_int_equal(qf_adaptive_init(&f, &s), QF_OK);
    assert_int_equal(f.window, 4);
    qf_adaptive_settings t = s;
    assert_int_equal(qf_adaptive_set(&t, "speed_lo", "5"), QF_OK);
    assert_int_equal(qf_adaptive_set(&t, "speed_hi", "4"), QF_OK);
    assert_int_equal(qf_adaptive_init(&f, &t), QF_ERR_PARAM);
    t = s;
    assert_int_equal(qf_adaptive_set(&t, "fast", "1,-1"), QF_OK);
    assert_int_equal(qf_adaptive_init(&f, &t), QF_ERR_PARAM);
    t = s;
    t.slow_length = 0;
    assert_int_equal(qf_adaptive_init(&f, &t), QF_ERR_PARAM);
    t = s;
    t.slow_ahead = NAN;
    assert_int_equal(qf_adaptive_init(&f, &t), QF_ERR_PARAM);
    /* the null checks of step */
    qf_pose out;
    qf_sample smp = tu_sample(0, QF_QUAT_IDENTITY);
    assert_int_equal(qf_adaptive_step(NULL, &smp, &out), QF_ERR_NULL);
    assert_int_equal(qf_adaptive_step(&f, NULL, &out), QF_ERR_NULL);
    assert_int_equal(qf_adaptive_step(&f, &smp, NULL), QF_ERR_NULL);
}

static void test_chain(void **state)
{
    qf_config c;
    assert_int_equal(qf_config_defaults(&c, QF_FILTER_ADAPTIVE), QF_OK);
    assert_int_equal(
        qf_config_parse(&c, "adaptive slow_ramp=12 fast_ramp=4 ahead=1 speed_window=4", NULL),
        QF_OK);
    assert_int_equal(c.family, QF_FILTER_ADAPTIVE);
    assert_string_equal(qf_family_name(QF_FILTER_ADAPTIVE), "adaptive");
    qf_chain ch;
    assert_int_equal(qf_chain_init(&ch, &c), QF_OK);
    qf_pose out;
    for (int i = 0; i < 40; i++) {
        qf_sample s = tu_sample((int64_t)i * DT_NS, tu_axis_angle(0, 1, 0, 0.01 * i));
        qf_status st = qf_chain_step(&ch, &s, &out);
        assert_int_equal(st, i < 12 ? QF_WARMUP : QF_OK);
    }
    assert_true(tu_angle(out.q, tu_axis_angle(0, 1, 0, 0.4)) < 2e-5);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_constant_velocity_is_extrapolated_exactly),
        cmocka_unit_test(test_constant_input_is_fixed_point),
        cmocka_unit_test(test_blend_extremes),
        cmocka_unit_test(test_repeated_timestamp),
        cmocka_unit_test(test_backward_time),
        cmocka_unit_test(test_nonfinite),
        cmocka_unit_test(test_zero_nonunit_lost),
        cmocka_unit_test(test_before_first_sample),
        cmocka_unit_test(test_resets),
        cmocka_unit_test(test_positions),
        cmocka_unit_test(test_extremes_stay_finite),
        cmocka_unit_test(test_settings),
        cmocka_unit_test(test_chain),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
