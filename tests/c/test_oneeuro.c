/* SPDX-License-Identifier: MIT */
#include <float.h>
#include <string.h>

#include "testutil.h"

#define DT_NS 8333333 /* 120 Hz */

static float norm3(qf_vec3 v) { return sqrtf(v.x * v.x + v.y * v.y + v.z * v.z); }

static qf_oneeuro make(float min_cutoff, float beta)
{
    qf_oneeuro_settings s = qf_oneeuro_defaults;
    s.min_cutoff_hz = min_cutoff;
    s.beta = beta;
    qf_oneeuro f;
    assert_int_equal(qf_oneeuro_init(&f, &s), QF_OK);
    return f;
}

/* A smooth, noisy, non-planar rotation. */
static qf_quat wobble(int i, uint64_t *rng)
{
    double t = i / 120.0;
    qf_quat a = tu_axis_angle(0.3, 1, 0.2, 0.6 * sin(2.1 * t));
    qf_quat b = tu_axis_angle(1, 0, 0.4, 0.3 * sin(3.7 * t + 1.0));
    qf_quat n = tu_axis_angle(tu_rand(rng) - 0.5, tu_rand(rng) - 0.5, tu_rand(rng) - 0.5,
                              0.01 * tu_rand(rng));
    return qf_quat_mul(qf_quat_mul(a, b), n);
}

static void test_constant_input_is_fixed_point(void **state)
{
    qf_oneeuro f = make(1.0f, 0.3f);
    qf_quat q = tu_axis_angle(1, 2, 3, 0.7);
    qf_pose out;
    for (int i = 0; i < 500; i++) {
        qf_sample s = tu_sample(1000 + (int64_t)i * DT_NS, q);
        assert_int_equal(qf_oneeuro_step(&f, &s, &out), QF_OK);
        assert_true(tu_angle(out.q, q) < 1e-6);
    }
    assert_true(norm3(f.omega_hat) < 1e-3f);
}

/* A 0.8 rad step: the output approaches monotonically, on the step's axis,
 * never overshooting (a first-order low-pass cannot overshoot). */
static void test_step_response_monotone(void **state)
{
    qf_oneeuro f = make(1.0f, 0.3f);
    qf_quat target = tu_axis_angle(0, 0, 1, 0.8);
    qf_pose out;
    qf_sample s = tu_sample(0, QF_QUAT_IDENTITY);
    qf_oneeuro_step(&f, &s, &out);
    double prev = 0.0; /* signed angle about z, resolved well by atan2 */
    for (int i = 1; i < 600; i++) {
        s = tu_sample((int64_t)i * DT_NS, target);
        assert_int_equal(qf_oneeuro_step(&f, &s, &out), QF_OK);
        double theta = 2.0 * atan2(out.q.z, out.q.w);
        if (0.8 - prev > 1e-3)
            assert_true(theta > prev);
        else
            assert_true(theta >= prev - 1e-6); /* float resolution near the target */
        assert_true(theta < 0.8 + 1e-6);
        assert_true(fabs(out.q.x) < 1e-6 && fabs(out.q.y) < 1e-6);
        prev = theta;
    }
    assert_true(prev > 0.8 - 1e-3);
}

static double lag_at_constant_speed(float beta)
{
    qf_oneeuro f = make(1.0f, beta);
    qf_pose out;
    const double rate = 3.0; /* rad/s, a brisk head turn */
    qf_quat q = QF_QUAT_IDENTITY;
    for (int i = 0; i < 120; i++) {
        q = tu_axis_angle(0, 1, 0, rate * i / 120.0);
        qf_sample s = tu_sample((int64_t)i * DT_NS, q);
        qf_oneeuro_step(&f, &s, &out);
    }
    return tu_angle(out.q, q);
}

static void test_higher_beta_less_lag(void **state)
{
    double lag0 = lag_at_constant_speed(0.0f);
    double lag1 = lag_at_constant_speed(0.3f);
    double lag2 = lag_at_constant_speed(3.0f);
    assert_true(lag1 < lag0);
    assert_true(lag2 < lag1);
    assert_true(lag2 > 0.0);
}

/* A reset restarts on the sample: the output is the input, the velocity 0. */
static void test_jump_and_gap_reset(void **state)
{
    qf_oneeuro f = make(1.0f, 0.3f);
    qf_pose out;
    int64_t t = 0;
    for (int i = 0; i < 30; i++, t += DT_NS) {
        qf_sample s = tu_sample(t, tu_axis_angle(1, 0, 0, 0.02 * i));
        qf_oneeuro_step(&f, &s, &out);
    }
    qf_quat far = tu_axis_angle(0, 0, 1, 2.0); /* > 90 degrees away */
    qf_sample s = tu_sample(t, far);
    assert_int_equal(qf_oneeuro_step(&f, &s, &out), QF_RESET_JUMP);
    assert_true(tu_angle(out.q, far) < 1e-6);
    assert_true(f.omega_hat.x == 0.0f && f.omega_hat.y == 0.0f && f.omega_hat.z == 0.0f);
    t += DT_NS;
    s = tu_sample(t, far);
    assert_int_equal(qf_oneeuro_step(&f, &s, &out), QF_OK);
    qf_quat near = tu_axis_angle(0, 0, 1, 2.1);
    s = tu_sample(t + 300000000, near); /* 300 ms gap */
    assert_int_equal(qf_oneeuro_step(&f, &s, &out), QF_RESET_GAP);
    assert_true(tu_angle(out.q, near) < 1e-6);
}

/* Positions: linear 1€, starting on the first sample that carries one. */
static void test_positions(void **state)
{
    qf_oneeuro f = make(1.0f, 0.3f);
    qf_pose out;
    qf_sample s = tu_sample(0, QF_QUAT_IDENTITY);
    qf_oneeuro_step(&f, &s, &out);
    s.t_ns = DT_NS;
    s.flags = QF_SAMPLE_POSITION;
    s.p = (qf_vec3){1.0f, 2.0f, 3.0f};
    qf_oneeuro_step(&f, &s, &out);
    assert_true(out.p.x == 1.0f && out.p.y == 2.0f && out.p.z == 3.0f);
    /* a step in x: moves toward the target, never past it, y and z untouched */
    float prev = 1.0f;
    for (int i = 2; i < 200; i++) {
        s.t_ns = (int64_t)i * DT_NS;
        s.p.x = 2.0f;
        qf_oneeuro_step(&f, &s, &out);
        if (2.0f - prev > 1e-3f)
            assert_true(out.p.x > prev);
        else
            assert_true(out.p.x >= prev);
        assert_true(out.p.x <= 2.0f);
        assert_true(out.p.y == 2.0f && out.p.z == 3.0f);
        prev = out.p.x;
    }
    /* samples without a position repeat the last one */
    s.flags = 0;
    s.p = (qf_vec3){0, 0, 0};
    s.t_ns += DT_NS;
    qf_oneeuro_step(&f, &s, &out);
    assert_true(out.p.x >= prev && out.p.x <= 2.0f);
    assert_true(prev > 2.0f - 1e-3f);
}

/* Hostile but admitted input: 1 ns apart, days apart, huge beta, positions
 * at the edge of the guard's range (+-QF_POSITION_MAX). Every output stays
 * finite and unit. */
static void test_extremes_stay_finite(void **state)
{
    qf_oneeuro_settings st = qf_oneeuro_defaults;
    st.beta = 1e30f;
    st.beta_position = 1e30f;
    st.d_cutoff_hz = 1e30f;
    st.guard.max_gap_ns = 0; /* never reset on gaps */
    qf_oneeuro f;
    assert_int_equal(qf_oneeuro_init(&f, &st), QF_OK);
    qf_pose out;
    int64_t t = INT64_MIN;
    uint64_t rng = 7;
    for (int i = 0; i < 400; i++) {
        qf_sample s = tu_sample(t, tu_axis_angle(1, 1, 0, 1.5 * tu_rand(&rng)));
        s.flags = QF_SAMPLE_POSITION;
        s.p = (qf_vec3){(i & 1) ? QF_POSITION_MAX : -QF_POSITION_MAX, 1e-30f, (float)i};
        qf_status r = qf_oneeuro_step(&f, &s, &out);
        assert_false(qf_status_is_reject(r));
        assert_pose_finite(&out);
        assert_true(fabs(qf_quat_norm(out.q) - 1.0) < 1e-5);
        t += (i % 3 == 0) ? 1 : (i % 3 == 1) ? INT64_C(86400000000000) : INT64_C(12345);
    }
    /* and the opposite extreme: tiny cutoffs keep the output near the start */
    st = qf_oneeuro_defaults;
    st.min_cutoff_hz = 1e-30f;
    st.beta = 0.0f;
    assert_int_equal(qf_oneeuro_init(&f, &st), QF_OK);
    for (int i = 0; i < 50; i++) {
        qf_sample s = tu_sample((int64_t)i * DT_NS, tu_axis_angle(0, 1, 0, 0.01 * i));
        qf_oneeuro_step(&f, &s, &out);
        assert_pose_finite(&out);
    }
    assert_true(tu_angle(out.q, QF_QUAT_IDENTITY) < 1e-6);
}

static void test_settings(void **state)
{
    qf_oneeuro_settings s = qf_oneeuro_defaults;
    assert_int_equal(qf_oneeuro_set(&s, "min_cutoff", "2.5"), QF_OK);
    assert_int_equal(qf_oneeuro_set(&s, "beta", "0"), QF_OK);
    assert_int_equal(qf_oneeuro_set(&s, "d_cutoff", "3"), QF_OK);
    assert_int_equal(qf_oneeuro_set(&s, "beta_position", "0.25"), QF_OK);
    assert_true(s.min_cutoff_hz == 2.5f && s.beta == 0.0f && s.d_cutoff_hz == 3.0f &&
                s.beta_position == 0.25f);
    qf_oneeuro_settings before = s;
    const char *bad[][2] = {{"min_cutoff", "0"},   {"min_cutoff", "-1"}, {"min_cutoff", "nan"},
                            {"min_cutoff", "inf"}, {"d_cutoff", "0"},    {"d_cutoff", "1e31"},
                            {"beta", "-0.1"},      {"beta", "x"},        {"beta_position", "-1"},
                            {"beta_position", ""}, {"gamma", "1"},       {"beta", "1 2"}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
        assert_int_equal(qf_oneeuro_set(&s, bad[i][0], bad[i][1]), QF_ERR_PARAM);
    assert_memory_equal(&s, &before, sizeof s);
    assert_int_equal(qf_oneeuro_set(NULL, "beta", "1"), QF_ERR_NULL);
    assert_int_equal(qf_oneeuro_set(&s, NULL, "1"), QF_ERR_NULL);
    assert_int_equal(qf_oneeuro_set(&s, "beta", NULL), QF_ERR_NULL);

    qf_oneeuro f;
    float bad_values[] = {0.0f, -1.0f, NAN, INFINITY};
    for (int i = 0; i < 4; i++) {
        s = qf_oneeuro_defaults;
        s.min_cutoff_hz = bad_values[i];
        assert_int_equal(qf_oneeuro_init(&f, &s), QF_ERR_PARAM);
        s = qf_oneeuro_defaults;
        s.d_cutoff_hz = bad_values[i];
        assert_int_equal(qf_oneeuro_init(&f, &s), QF_ERR_PARAM);
        if (bad_values[i] == 0.0f) continue; /* beta = 0 is valid */
        s = qf_oneeuro_defaults;
        s.beta = bad_values[i];
        assert_int_equal(qf_oneeuro_init(&f, &s), QF_ERR_PARAM);
        s = qf_oneeuro_defaults;
        s.beta_position = bad_values[i];
        assert_int_equal(qf_oneeuro_init(&f, &s), QF_ERR_PARAM);
    }
    s = qf_oneeuro_defaults;
    s.guard.unit_tolerance = 0.0f;
    assert_int_equal(qf_oneeuro_init(&f, &s), QF_ERR_PARAM);
    assert_int_equal(qf_oneeuro_init(NULL, NULL), QF_ERR_NULL);
    assert_int_equal(qf_oneeuro_init(&f, NULL), QF_OK);
    qf_sample in = tu_sample(0, QF_QUAT_IDENTITY);
    qf_pose out;
    assert_int_equal(qf_oneeuro_step(NULL, &in, &out), QF_ERR_NULL);
    assert_int_equal(qf_oneeuro_step(&f, NULL, &out), QF_ERR_NULL);
    assert_int_equal(qf_oneeuro_step(&f, &in, NULL), QF_ERR_NULL);
    qf_oneeuro_reset(NULL); /* no crash */
}

/* Through the registry: same numbers as the direct API, reset restarts. */
static void test_chain(void **state)
{
    qf_config c;
    size_t pos = 0;
    assert_int_equal(qf_config_defaults(&c, QF_FILTER_NONE), QF_OK);
    assert_int_equal(qf_config_parse(&c, "oneeuro min_cutoff=2 beta=0.1 d_cutoff=1.5", &pos),
                     QF_OK);
    assert_int_equal(c.family, QF_FILTER_ONEEURO);
    assert_string_equal(qf_family_name(QF_FILTER_ONEEURO), "oneeuro");
    assert_int_equal(qf_config_parse(&c, "oneeuro beta=-1", &pos), QF_ERR_PARAM);
    assert_int_equal(pos, 8);
    static qf_chain ch;
    assert_int_equal(qf_chain_init(&ch, &c), QF_OK);
    qf_oneeuro_settings s = qf_oneeuro_defaults;
    s.min_cutoff_hz = 2.0f;
    s.beta = 0.1f;
    s.d_cutoff_hz = 1.5f;
    qf_oneeuro f;
    qf_oneeuro_init(&f, &s);
    uint64_t rng = 3;
    for (int pass = 0; pass < 2; pass++) {
        for (int i = 0; i < 100; i++) {
            qf_sample in = tu_sample((int64_t)i * DT_NS, wobble(i, &rng));
            qf_pose a, b;
            assert_int_equal(qf_chain_step(&ch, &in, &a), qf_oneeuro_step(&f, &in, &b));
            assert_memory_equal(&a, &b, sizeof a);
        }
        qf_chain_reset(&ch);
        qf_oneeuro_reset(&f);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_constant_input_is_fixed_point),
        cmocka_unit_test(test_step_response_monotone),
        cmocka_unit_test(test_higher_beta_less_lag),
        cmocka_unit_test(test_jump_and_gap_reset),
        cmocka_unit_test(test_positions),
        cmocka_unit_test(test_extremes_stay_finite),
        cmocka_unit_test(test_settings),
        cmocka_unit_test(test_chain),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
