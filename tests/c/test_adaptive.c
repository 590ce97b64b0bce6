/* SPDX-License-Identifier: MIT */
/* The speed-adaptive filter (include/qfilter/adaptive.h, docs/filters.md). */
#include <math.h>
#include <stdio.h>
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

static void run(const qf_adaptive_settings *settings, int n, int extra_at, bad_fn bad,
                qf_status expect, qf_pose *outs)
{
    qf_adaptive f;
    assert_int_equal(qf_adaptive_init(&f, settings), QF_OK);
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

static void check_rejection_with(const qf_adaptive_settings *settings, bad_fn bad, qf_status expect)
{
    enum { N = 200 };
    qf_pose clean[N], dirty[N];
    run(settings, N, -1, bad, expect, clean);
    run(settings, N, 80, bad, expect, dirty);
    assert_memory_equal(clean, dirty, sizeof clean);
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
    assert_true(s.fast_length == 3 && s.coef.kernel.fast[0] == 0.25f &&
                s.coef.kernel.fast[1] == 0.5f && s.coef.kernel.fast[2] == 0.25f);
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

/* ---- the explicit knots/weights form ------------------------------------ */

static void set_ok(qf_adaptive_settings *s, const char *key, const char *value)
{
    assert_int_equal(qf_adaptive_set(s, key, value), QF_OK);
}

/* "a,b,c" of n floats, each printed with 9 significant digits (exact for
 * float32, so the text round-trips bit for bit). */
static void weights_text(const float *a, int n, char *buf, size_t cap)
{
    size_t used = 0;
    for (int k = 0; k < n; k++)
        used += (size_t)snprintf(buf + used, cap - used, k ? ",%.9g" : "%.9g", (double)a[k]);
}

/* The slow/fast keys generate the 2-knot form: the same filter spelled out
 * as knots=speed_lo,speed_hi with the generator's weights (read from the
 * initialised filter, printed and parsed back) gives bit-identical output. */
static void test_explicit_two_knots_equal_the_generator(void **state)
{
    qf_adaptive_settings gen = qf_adaptive_defaults;
    set_ok(&gen, "slow", "1,4,6,4,1,1,2");
    set_ok(&gen, "fast_ramp", "3");
    set_ok(&gen, "slow_ahead", "0.5");
    set_ok(&gen, "fast_ahead", "1.25");
    set_ok(&gen, "speed_lo", "0.4");
    set_ok(&gen, "speed_hi", "1.7");
    set_ok(&gen, "speed_window", "3");
    qf_adaptive a;
    assert_int_equal(qf_adaptive_init(&a, &gen), QF_OK);
    qf_adaptive_settings ex = qf_adaptive_defaults;
    char buf[512];
    set_ok(&ex, "knots", "0.4,1.7");
    weights_text(a.w.a[0], a.n, buf, sizeof buf);
    set_ok(&ex, "weights0", buf);
    weights_text(a.w.a[1], a.n, buf, sizeof buf);
    set_ok(&ex, "weights1", buf);
    set_ok(&ex, "speed_window", "3");
    qf_adaptive b;
    assert_int_equal(qf_adaptive_init(&b, &ex), QF_OK);
    assert_int_equal(b.n, a.n);
    uint64_t rng = 5;
    for (int i = 0; i < 300; i++) {
        /* speeds sweep through both knots: 0..3 deg/sample */
        qf_sample s = tu_sample((int64_t)i * DT_NS, wobble(i, &rng));
        s.q = qf_quat_mul(tu_axis_angle(0, 0, 1, 0.05 * sin(i / 20.0) * i / 10.0), s.q);
        qf_pose oa, ob;
        assert_int_equal(qf_adaptive_step(&a, &s, &oa), qf_adaptive_step(&b, &s, &ob));
        assert_memory_equal(&oa, &ob, sizeof oa);
    }
}

/* One offset (n = 1, speed window 1) under constant angular velocity w about
 * a fixed axis: x_1 is exactly -w/2 (half angle), the speed is w, and the
 * output trails the sample by A(w) * w. So the angle between output and
 * sample reads the interpolated weight A(w) directly. */
static double weight_at(const qf_adaptive_settings *s, double deg_per_sample)
{
    qf_adaptive f;
    assert_int_equal(qf_adaptive_init(&f, s), QF_OK);
    const double w = deg_per_sample * 3.14159265358979323846 / 180.0;
    qf_pose out;
    qf_quat q = QF_QUAT_IDENTITY;
    for (int i = 0; i < 10; i++) {
        q = tu_axis_angle(0.6, 0, 0.8, w * i);
        qf_sample smp = tu_sample((int64_t)i * DT_NS, q);
        qf_adaptive_step(&f, &smp, &out);
    }
    /* out = q_i exp(A x_1) is the sample rotated back by A w: |A| from the
     * angle, the sign from which side of the sample it lies on */
    const double mag = tu_angle(out.q, q) / w;
    const qf_quat behind = tu_axis_angle(0.6, 0, 0.8, w * (9 - mag));
    const qf_quat ahead = tu_axis_angle(0.6, 0, 0.8, w * (9 + mag));
    return tu_angle(out.q, behind) <= tu_angle(out.q, ahead) ? mag : -mag;
}

static void test_interpolation_at_between_and_beyond_knots(void **state)
{
    qf_adaptive_settings s = qf_adaptive_defaults;
    set_ok(&s, "knots", "1,2,4,4");
    set_ok(&s, "weights0", "0.2");
    set_ok(&s, "weights1", "0.6");
    set_ok(&s, "weights2", "-0.4");
    set_ok(&s, "weights3", "0.3");
    set_ok(&s, "speed_window", "1");
    const double tol = 2e-4;
    assert_true(fabs(weight_at(&s, 0.5) - 0.2) < tol);  /* below s_0: A^(0) */
    assert_true(fabs(weight_at(&s, 1.0) - 0.2) < tol);  /* at s_0 */
    assert_true(fabs(weight_at(&s, 1.25) - 0.3) < tol); /* a quarter to s_1 */
    assert_true(fabs(weight_at(&s, 2.0) - 0.6) < tol);  /* at s_1 */
    assert_true(fabs(weight_at(&s, 3.0) - 0.1) < tol);  /* halfway s_1..s_2 */
    assert_true(fabs(weight_at(&s, 3.9) - -0.35) < tol);
    /* s_2 = s_3: a step to the last set at the repeated knot, constant beyond */
    assert_true(fabs(weight_at(&s, 4.0) - 0.3) < tol);
    assert_true(fabs(weight_at(&s, 9.0) - 0.3) < tol);
    /* one knot: constant weights at every speed */
    qf_adaptive_settings one = qf_adaptive_defaults;
    set_ok(&one, "knots", "2");
    set_ok(&one, "weights0", "0.45");
    set_ok(&one, "speed_window", "1");
    assert_true(fabs(weight_at(&one, 0.3) - 0.45) < tol);
    assert_true(fabs(weight_at(&one, 7.0) - 0.45) < tol);
}

/* speed_lag=L measures the speed between q_{i-L} and q_{i-L-M}: a jump in the
 * newest sample alone does not move the weights. */
static void test_speed_lag_ignores_the_newest_sample(void **state)
{
    qf_adaptive_settings s = qf_adaptive_defaults;
    set_ok(&s, "knots", "0.5,1");
    set_ok(&s, "weights0", "0.5,0.25,0.125");
    set_ok(&s, "weights1", "-0.5,0,0");
    set_ok(&s, "speed_window", "2");
    set_ok(&s, "speed_lag", "1");
    qf_adaptive f;
    assert_int_equal(qf_adaptive_init(&f, &s), QF_OK);
    qf_pose out;
    const qf_quat still = tu_axis_angle(0, 1, 0, 0.3);
    for (int i = 0; i < 8; i++) {
        qf_sample smp = tu_sample((int64_t)i * DT_NS, still);
        qf_adaptive_step(&f, &smp, &out);
    }
    /* newest sample 5 degrees away: lag 1 sees speed 0 (weights0, the output
     * moves back by sum A = 0.875 of the jump); without the lag the speed is
     * 5 deg/sample (weights1: 0.5 of the jump ahead) */
    const double jump = 5.0 * 3.14159265358979323846 / 180.0;
    qf_sample smp = tu_sample(8 * DT_NS, qf_quat_mul(still, tu_axis_angle(0, 1, 0, jump)));
    qf_adaptive g = f;
    assert_int_equal(qf_adaptive_step(&f, &smp, &out), QF_OK);
    assert_true(tu_angle(out.q, qf_quat_mul(still, tu_axis_angle(0, 1, 0, 0.125 * jump))) < 1e-5);
    g.speed_lag = 0;
    assert_int_equal(qf_adaptive_step(&g, &smp, &out), QF_OK);
    assert_true(tu_angle(out.q, qf_quat_mul(still, tu_axis_angle(0, 1, 0, 1.5 * jump))) < 1e-5);
}

static void test_explicit_bad_values(void **state)
{
    qf_adaptive_settings s = qf_adaptive_defaults;
    const char *bad[][2] = {
        {"knots", "2,1"},    {"knots", "-0.1"},    {"knots", "181"},    {"knots", "1,2,3,4,5"},
        {"knots", "nan"},    {"knots", ""},        {"knots", "1,,2"},   {"speed_lag", "-1"},
        {"speed_lag", "32"}, {"speed_lag", "1.5"}, {"weights0", "0.5"}, /* before knots= (generator
                                                                           form: the storage holds
                                                                           kernels) */
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
        assert_int_equal(qf_adaptive_set(&s, bad[i][0], bad[i][1]), QF_ERR_PARAM);
    assert_memory_equal(&s, &qf_adaptive_defaults, sizeof s); /* failed sets change nothing */
    set_ok(&s, "knots", "1,2,3,4");
    qf_adaptive_settings before = s;
    const char *bad_weights[][2] = {
        {"weights0", "0.1,nan"},
        {"weights0", "inf"},
        {"weights0", "300"},
        {"weights1", "200,-57"},
        {"weights4", "0.1"},
        {"weights", "0.1"},
        {"weightsx", "0.1"},
        {"weights00", "0.1"},
        {"weights0", ""},
        {"weights0", "0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0"}, /* 17 > QF_ADAPTIVE_MAX_KNOT_TAPS */
    };
    for (size_t i = 0; i < sizeof bad_weights / sizeof bad_weights[0]; i++)
        assert_int_equal(qf_adaptive_set(&s, bad_weights[i][0], bad_weights[i][1]), QF_ERR_PARAM);
    assert_memory_equal(&s, &before, sizeof s);
    /* the sum bound is inclusive: 256 exactly is accepted; 16 offsets fit */
    set_ok(&s, "weights0", "128,-128");
    set_ok(&s, "weights3", "0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0.5");
    /* the explicit form: sets only for the knots given, and no kernel keys
     * (they share the storage) */
    set_ok(&s, "knots", "1");
    assert_int_equal(qf_adaptive_set(&s, "weights1", "0.5"), QF_ERR_PARAM);
    const char *kernel_keys[] = {"slow",      "fast",          "slow_ramp",
                                 "fast_ramp", "slow_binomial", "fast_binomial"};
    for (int i = 0; i < 6; i++)
        assert_int_equal(qf_adaptive_set(&s, kernel_keys[i], "2"), QF_ERR_PARAM);
    /* knots= again keeps the weights of the explicit form; from the generator
     * form it starts with no sets (nothing stale from the kernels) */
    set_ok(&s, "knots", "1,2,3,4");
    assert_true(s.weight_length[3] == 16 && s.coef.weights[3][15] == 0.5f);
    s = qf_adaptive_defaults;
    set_ok(&s, "knots", "1,2");
    assert_true(s.weight_length[0] == 0 && s.weight_length[1] == 0 && s.coef.weights[0][0] == 0.0f);
    /* cross-checks at init: a missing set, sets of different lengths, a speed
     * window (plus lag) beyond the sets, corrupted fields */
    qf_adaptive f;
    s = qf_adaptive_defaults;
    set_ok(&s, "knots", "1,2");
    set_ok(&s, "weights0", "0.1,0.2,0.3");
    set_ok(&s, "speed_window", "2");
    assert_int_equal(qf_adaptive_init(&f, &s), QF_ERR_PARAM); /* no weights1 */
    set_ok(&s, "weights1", "0.1,0.2");
    assert_int_equal(qf_adaptive_init(&f, &s), QF_ERR_PARAM); /* lengths 3 and 2 */
    set_ok(&s, "weights1", "0.1,0.2,0");
    assert_int_equal(qf_adaptive_init(&f, &s), QF_OK);
    assert_int_equal(f.n, 3);
    set_ok(&s, "speed_lag", "2");
    assert_int_equal(qf_adaptive_init(&f, &s), QF_ERR_PARAM); /* 2 + 2 > 3 offsets */
    set_ok(&s, "speed_lag", "1");
    assert_int_equal(qf_adaptive_init(&f, &s), QF_OK);
    qf_adaptive_settings t = s;
    t.knots_deg[1] = 0.5f; /* decreasing */
    assert_int_equal(qf_adaptive_init(&f, &t), QF_ERR_PARAM);
    t = s;
    t.knot_count = QF_ADAPTIVE_MAX_KNOTS + 1;
    assert_int_equal(qf_adaptive_init(&f, &t), QF_ERR_PARAM);
    t = s;
    t.knot_count = -1;
    assert_int_equal(qf_adaptive_init(&f, &t), QF_ERR_PARAM);
    t = s;
    t.coef.weights[1][2] = NAN;
    assert_int_equal(qf_adaptive_init(&f, &t), QF_ERR_PARAM);
    t = s;
    t.coef.weights[0][0] = 1e30f;
    assert_int_equal(qf_adaptive_init(&f, &t), QF_ERR_PARAM);
    t = s;
    t.knots_deg[0] = NAN;
    assert_int_equal(qf_adaptive_init(&f, &t), QF_ERR_PARAM);
    /* the explicit form ignores the generator's kernels, even broken ones */
    t = s;
    t.slow_length = 0;
    assert_int_equal(qf_adaptive_init(&f, &t), QF_OK);
}

/* The guard's rejections leave the explicit form's state untouched too, with
 * the speed lag and 4 knots in play. */
static void test_explicit_bad_samples(void **state)
{
    qf_adaptive_settings s = qf_adaptive_defaults;
    set_ok(&s, "knots", "0.1,0.3,0.8,2");
    set_ok(&s, "weights0", "0.2,0.18,0.15,0.12,0.1,0.08,0.06,0.04");
    set_ok(&s, "weights1", "0.3,0.2,0.1,0.05,0.05,0,0,0");
    set_ok(&s, "weights2", "0.2,0.1,0,-0.05,0,0,0,0");
    set_ok(&s, "weights3", "-0.6,-0.2,0,0,0,0,0,0");
    set_ok(&s, "speed_window", "4");
    set_ok(&s, "speed_lag", "1");
    check_rejection_with(&s, repeat_ts, QF_REJECT_TIME);
    check_rejection_with(&s, repeat_identical, QF_REJECT_TIME);
    check_rejection_with(&s, backwards, QF_REJECT_TIME);
    check_rejection_with(&s, nan_q, QF_REJECT_NONFINITE);
    check_rejection_with(&s, inf_p, QF_REJECT_NONFINITE);
    check_rejection_with(&s, zero_q, QF_REJECT_ZERO);
    check_rejection_with(&s, nonunit_q, QF_REJECT_NONUNIT);
    check_rejection_with(&s, lost, QF_REJECT_LOST);
}

/* 4 knots x 15 weights at 9 significant digits parse as one settings text. */
static void test_chain_long_explicit_text(void **state)
{
    char text[2048];
    size_t used = (size_t)snprintf(text, sizeof text, "adaptive knots=0.1,0.35,0.9,2.5");
    for (int j = 0; j < 4; j++) {
        used += (size_t)snprintf(text + used, sizeof text - used, " weights%d=", j);
        for (int k = 0; k < 15; k++)
            used += (size_t)snprintf(text + used, sizeof text - used, k ? ",%.9g" : "%.9g",
                                     -1.23456789e-05 * (j + 1) * (k + 1));
    }
    snprintf(text + used, sizeof text - used, " speed_window=4 speed_lag=1");
    qf_config c;
    assert_int_equal(qf_config_defaults(&c, QF_FILTER_NONE), QF_OK);
    size_t err = 0;
    assert_int_equal(qf_config_parse(&c, text, &err), QF_OK);
    assert_int_equal(c.s.adaptive.knot_count, 4);
    assert_int_equal(c.s.adaptive.weight_length[3], 15);
    assert_true(c.s.adaptive.coef.weights[3][14] == (float)(-1.23456789e-05 * 4 * 15));
    qf_chain ch;
    assert_int_equal(qf_chain_init(&ch, &c), QF_OK);
}

/* ---- the incremental form (form=incremental, header) ---------------------- */

/* About a fixed axis the displacements commute, so the sums of the
 * consecutive displacements are the offsets exactly: constant velocity is
 * still extrapolated exactly, for either set and any blend. */
static void test_incremental_constant_velocity(void **state)
{
    const double deg = 3.14159265358979323846 / 180;
    const char *slow[] = {"ahead", "2", "form", "incremental", NULL};
    check_constant_velocity(slow, 2.0, 0.1 * deg);
    check_constant_velocity(slow, 2.0, 5.0 * deg);
    const char *mid[] = {"slow_binomial", "6",    "fast_ramp",   "3", "ahead",
                         "1.5",           "form", "incremental", NULL};
    check_constant_velocity(mid, 1.5, 0.8 * deg);
    const char *none[] = {"ahead", "0", "form", "incremental", NULL};
    check_constant_velocity(none, 0.0, 1.0 * deg);
}

static void explicit_knots(qf_adaptive_settings *s, const char *form)
{
    *s = qf_adaptive_defaults;
    set_ok(s, "knots", "0.1,0.3,0.8,2");
    set_ok(s, "weights0", "0.2,0.18,0.15,0.12,0.1,0.08,0.06,0.04");
    set_ok(s, "weights1", "0.3,0.2,0.1,0.05,0.05,0,0,0");
    set_ok(s, "weights2", "0.2,0.1,0,-0.05,0,0,0,0");
    set_ok(s, "weights3", "-0.6,-0.2,0,0,0,0,0,0");
    set_ok(s, "speed_window", "4");
    set_ok(s, "speed_lag", "1");
    set_ok(s, "form", form);
}

/* About a fixed axis with a varying speed (every segment and blend of the 4
 * knots visited) the two forms are the same filter: they agree to float
 * rounding, positions included. The same motion about a tumbling axis makes
 * them differ (the commutator terms), which shows the comparison can fail. */
/* the generator with sets longer than QF_ADAPTIVE_MAX_KNOT_TAPS */
static void long_generator(qf_adaptive_settings *s, const char *form)
{
    *s = qf_adaptive_defaults;
    set_ok(s, "slow_ramp", "24");
    set_ok(s, "fast_ramp", "5");
    set_ok(s, "ahead", "1");
    set_ok(s, "speed_lo", "0.5");
    set_ok(s, "speed_hi", "3");
    set_ok(s, "speed_window", "5");
    set_ok(s, "form", form);
}

static void run_forms(int tumble, int generator, double *max_rad, double *max_pos)
{
    qf_adaptive_settings sd, si;
    (generator ? long_generator : explicit_knots)(&sd, "direct");
    (generator ? long_generator : explicit_knots)(&si, "incremental");
    qf_adaptive fd, fi;
    assert_int_equal(qf_adaptive_init(&fd, &sd), QF_OK);
    assert_int_equal(qf_adaptive_init(&fi, &si), QF_OK);
    *max_rad = *max_pos = 0.0;
    for (int i = 0; i < 400; i++) {
        const double t = i / 60.0;
        const double angle = 1.2 * sin(1.3 * t) + 0.4 * sin(7.0 * t);
        qf_quat q = tu_axis_angle(0.3, -1, 0.5, angle);
        if (tumble) q = qf_quat_mul(q, tu_axis_angle(1, 0.2, 0, 1.5 * sin(8.0 * t)));
        qf_sample s = tu_sample((int64_t)i * DT_NS, q);
        s.flags = QF_SAMPLE_POSITION;
        s.p = vec3(0.2f * sinf(0.07f * (float)i), 1.6f, 0.003f * (float)i);
        qf_pose od, oi;
        const qf_status std_ = qf_adaptive_step(&fd, &s, &od);
        assert_int_equal(qf_adaptive_step(&fi, &s, &oi), std_);
        const double d = tu_angle(od.q, oi.q);
        if (d > *max_rad) *max_rad = d;
        const double dp = fabs((double)od.p.x - oi.p.x) + fabs((double)od.p.y - oi.p.y) +
                          fabs((double)od.p.z - oi.p.z);
        if (dp > *max_pos) *max_pos = dp;
    }
}

static void test_incremental_equals_direct_about_a_fixed_axis(void **state)
{
    double rad, pos;
    for (int generator = 0; generator <= 1; generator++) {
        run_forms(0, generator, &rad, &pos);
        assert_true(rad < 2e-6); /* float rounding (measured 2.5e-7) */
        assert_true(pos < 1e-5);
        run_forms(1, generator, &rad, &pos);
        assert_true(rad > 2e-5); /* the commutator terms (measured 3.1e-4) */
        assert_true(pos < 1e-5); /* positions are the same sums either way */
    }
}

/* Rejections leave the incremental state untouched as well. */
static void test_incremental_bad_samples(void **state)
{
    qf_adaptive_settings s;
    explicit_knots(&s, "incremental");
    check_rejection_with(&s, repeat_ts, QF_REJECT_TIME);
    check_rejection_with(&s, repeat_identical, QF_REJECT_TIME);
    check_rejection_with(&s, backwards, QF_REJECT_TIME);
    check_rejection_with(&s, nan_q, QF_REJECT_NONFINITE);
    check_rejection_with(&s, inf_p, QF_REJECT_NONFINITE);
    check_rejection_with(&s, zero_q, QF_REJECT_ZERO);
    check_rejection_with(&s, nonunit_q, QF_REJECT_NONUNIT);
    check_rejection_with(&s, lost, QF_REJECT_LOST);
}

/* Resets restart the displacement history (all zero: the sample held
 * still), positions start on the first sample carrying one, and the wide
 * log/exp paths stay finite. */
static void test_incremental_resets_positions_extremes(void **state)
{
    const char *keys[] = {"slow_ramp", "5",    "fast_ramp",   "2", "speed_window",
                          "2",         "form", "incremental", NULL};
    qf_adaptive f = make(keys);
    qf_pose out;
    int64_t t = 0;
    for (int i = 0; i < 30; i++, t += DT_NS) {
        qf_sample s = tu_sample(t, tu_axis_angle(1, 0, 0, 0.02 * i));
        qf_adaptive_step(&f, &s, &out);
    }
    qf_quat far = tu_axis_angle(0, 0, 1, 2.0);
    qf_sample s = tu_sample(t, far);
    assert_int_equal(qf_adaptive_step(&f, &s, &out), QF_RESET_JUMP);
    assert_true(tu_angle(out.q, far) < 1e-6);
    for (int k = 2; k <= 7; k++) {
        t += DT_NS;
        s = tu_sample(t, far);
        assert_int_equal(qf_adaptive_step(&f, &s, &out), k < 6 ? QF_WARMUP : QF_OK);
        assert_true(tu_angle(out.q, far) < 1e-6);
    }
    const char *pkeys[] = {"ahead", "1", "form", "incremental", NULL};
    f = make(pkeys);
    for (int i = 0; i < 80; i++) {
        s = tu_sample((int64_t)i * DT_NS, QF_QUAT_IDENTITY);
        if (i >= 10) {
            s.flags = QF_SAMPLE_POSITION;
            s.p = vec3(0.01f * (float)i, -0.02f * (float)i, 1.0f);
        }
        qf_adaptive_step(&f, &s, &out);
        if (i < 10) assert_true(out.p.x == 0.0f && out.p.y == 0.0f && out.p.z == 0.0f);
        if (i == 10) assert_true(fabsf(out.p.x - 0.1f) < 1e-6f);
        if (i >= 10 + f.window) {
            assert_true(fabsf(out.p.x - 0.01f * (float)(i + 1)) < 1e-5f);
            assert_true(fabsf(out.p.y + 0.02f * (float)(i + 1)) < 1e-5f);
        }
    }
    const char *xkeys[] = {"ahead", "64",           "slow_ramp", "32",   "fast_binomial",
                           "1",     "speed_window", "1",         "form", "incremental",
                           NULL};
    f = make(xkeys);
    for (int i = 0; i < 200; i++) {
        s = tu_sample((int64_t)i * DT_NS, tu_axis_angle(i % 2, 1, i % 3, 1.39 * i));
        qf_adaptive_step(&f, &s, &out);
        assert_pose_finite(&out);
        assert_true(fabs(out.q.w * out.q.w + out.q.x * out.q.x + out.q.y * out.q.y +
                         out.q.z * out.q.z - 1.0) < 1e-4);
    }
}

static void test_form_setting(void **state)
{
    qf_adaptive_settings s = qf_adaptive_defaults;
    assert_int_equal(s.form, QF_ADAPTIVE_DIRECT);
    assert_int_equal(qf_adaptive_set(&s, "form", "incremental"), QF_OK);
    assert_int_equal(s.form, QF_ADAPTIVE_INCREMENTAL);
    assert_int_equal(qf_adaptive_set(&s, "form", "direct"), QF_OK);
    assert_int_equal(s.form, QF_ADAPTIVE_DIRECT);
    assert_int_equal(qf_adaptive_set(&s, "form", "Incremental"), QF_ERR_PARAM);
    assert_int_equal(qf_adaptive_set(&s, "form", ""), QF_ERR_PARAM);
    assert_int_equal(s.form, QF_ADAPTIVE_DIRECT);
    qf_adaptive f;
    s.form = 2;
    assert_int_equal(qf_adaptive_init(&f, &s), QF_ERR_PARAM);
    s.form = -1;
    assert_int_equal(qf_adaptive_init(&f, &s), QF_ERR_PARAM);
    qf_config c;
    assert_int_equal(qf_config_defaults(&c, QF_FILTER_NONE), QF_OK);
    size_t err = 0;
    assert_int_equal(qf_config_parse(&c, "adaptive slow_ramp=8 form=incremental", &err), QF_OK);
    assert_int_equal(c.s.adaptive.form, QF_ADAPTIVE_INCREMENTAL);
    qf_chain ch;
    assert_int_equal(qf_chain_init(&ch, &c), QF_OK);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_constant_velocity_is_extrapolated_exactly),
        cmocka_unit_test(test_constant_input_is_fixed_point),
        cmocka_unit_test(test_blend_extremes),
        cmocka_unit_test(test_resets),
        cmocka_unit_test(test_positions),
        cmocka_unit_test(test_extremes_stay_finite),
        cmocka_unit_test(test_settings),
        cmocka_unit_test(test_chain),
        cmocka_unit_test(test_explicit_two_knots_equal_the_generator),
        cmocka_unit_test(test_interpolation_at_between_and_beyond_knots),
        cmocka_unit_test(test_speed_lag_ignores_the_newest_sample),
        cmocka_unit_test(test_explicit_bad_values),
        cmocka_unit_test(test_explicit_bad_samples),
        cmocka_unit_test(test_chain_long_explicit_text),
        cmocka_unit_test(test_incremental_constant_velocity),
        cmocka_unit_test(test_incremental_equals_direct_about_a_fixed_axis),
        cmocka_unit_test(test_incremental_bad_samples),
        cmocka_unit_test(test_incremental_resets_positions_extremes),
        cmocka_unit_test(test_form_setting),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
