/* SPDX-License-Identifier: MIT */
/* Kalman filter on quaternion components (src/kalman.c, docs/filters.md).
 * The full-matrix equivalence is proven against filterpy in
 * tests/py/test_kalman_oracle.py; here: known values, behaviour, guard. */
#include <string.h>

#include "testutil.h"

#define STEP_NS 8333333 /* 120 Hz */

static qf_kalman make(qf_kalman_model model, float process, float measure, float tau)
{
    qf_kalman_settings s = qf_kalman_defaults;
    s.model = model;
    s.process = process;
    s.measure = measure;
    s.tau = tau;
    qf_kalman f;
    assert_int_equal(qf_kalman_init(&f, &s), QF_OK);
    return f;
}

static qf_quat motion(int i)
{
    double t = i / 120.0;
    return tu_axis_angle(1.0, 0.5 * sin(0.7 * t), 0.3 * cos(0.4 * t), 0.8 * sin(1.1 * t));
}

static void test_defaults_documented(void **state)
{
    assert_int_equal(qf_kalman_defaults.model, QF_KALMAN_CV);
    assert_float_equal(qf_kalman_defaults.process, 1e-3f, 0.0f);
    assert_float_equal(qf_kalman_defaults.measure, 1e-1f, 0.0f);
    assert_float_equal(qf_kalman_defaults.tau, 0.0f, 0.0f);
    qf_kalman f;
    assert_int_equal(qf_kalman_init(&f, NULL), QF_OK);
    assert_int_equal(f.settings.model, QF_KALMAN_CV);
}

static void test_constant_input_constant_output(void **state)
{
    qf_quat q = tu_axis_angle(-0.3, 1, 0.2, 2.5);
    for (int model = 0; model < 2; model++) {
        qf_kalman f = make((qf_kalman_model)model, 3e-4f, 1.0f, 3.0f);
        for (int i = 0; i < 100; i++) {
            qf_sample in = tu_sample((int64_t)i * STEP_NS, q);
            qf_pose out;
            assert_int_equal(qf_kalman_step(&f, &in, &out), QF_OK); /* W = 1 */
            assert_true(tu_angle(out.q, q) < 1e-6);
        }
    }
}

static void test_first_update_by_hand(void **state)
{
    /* start: x = (z0, 0), P = R I. Sample 1, cv: predicted P = [2R+Q R; R R+Q],
     * k = (2R+Q, R) / (3R+Q), x_q = z0 + k0 (z1 - z0), x_v = k1 (z1 - z0).
     * Sample 2 (tau = 1 output): predicted again from the updated P. */
    const double Q = 0.01, R = 0.2;
    qf_kalman f = make(QF_KALMAN_CV, (float)Q, (float)R, 1.0f);
    qf_quat z0 = tu_axis_angle(0, 0, 1, 0.1), z1 = tu_axis_angle(0, 0, 1, 0.2),
            z2 = tu_axis_angle(0, 1, 1, 0.25);
    qf_sample s0 = tu_sample(0, z0), s1 = tu_sample(STEP_NS, z1), s2 = tu_sample(2 * STEP_NS, z2);
    qf_pose out;
    assert_int_equal(qf_kalman_step(&f, &s0, &out), QF_OK);
    assert_memory_equal(&out.q, &z0, sizeof z0);
    assert_int_equal(qf_kalman_step(&f, &s1, &out), QF_OK);
    double a00 = 2 * R + Q, a01 = R, a11 = R + Q, s = a00 + R;
    double k0 = a00 / s, k1 = a01 / s;
    double Z0[4] = {z0.w, z0.x, z0.y, z0.z}, Z1[4] = {z1.w, z1.x, z1.y, z1.z};
    double Z2[4] = {z2.w, z2.x, z2.y, z2.z}, xq[4], xv[4], o[4], n = 0;
    for (int c = 0; c < 4; c++) {
        xq[c] = Z0[c] + k0 * (Z1[c] - Z0[c]);
        xv[c] = k1 * (Z1[c] - Z0[c]);
        o[c] = xq[c] + xv[c];
        n += o[c] * o[c];
    }
    qf_quat expect1 = {(float)(o[0] / sqrt(n)), (float)(o[1] / sqrt(n)), (float)(o[2] / sqrt(n)),
                       (float)(o[3] / sqrt(n))};
    assert_true(tu_angle(out.q, expect1) < 1e-6);
    assert_float_equal(f.P[0], a00 - k0 * a00, 1e-7);
    assert_float_equal(f.P[1], a01 - k0 * a01, 1e-7);
    assert_float_equal(f.P[2], a11 - k1 * a01, 1e-7);
    /* second update */
    double p00 = a00 - k0 * a00, p01 = a01 - k0 * a01, p11 = a11 - k1 * a01;
    a00 = p00 + 2 * p01 + p11 + Q;
    a01 = p01 + p11;
    s = a00 + R;
    k0 = a00 / s;
    k1 = a01 / s;
    n = 0;
    for (int c = 0; c < 4; c++) {
        double qp = xq[c] + xv[c], e = Z2[c] - qp;
        xq[c] = qp + k0 * e;
        xv[c] = xv[c] + k1 * e;
        o[c] = xq[c] + xv[c];
        n += o[c] * o[c];
    }
    qf_quat expect2 = {(float)(o[0] / sqrt(n)), (float)(o[1] / sqrt(n)), (float)(o[2] / sqrt(n)),
                       (float)(o[3] / sqrt(n))};
    assert_int_equal(qf_kalman_step(&f, &s2, &out), QF_OK);
    assert_true(tu_angle(out.q, expect2) < 1e-6);
}

static void test_steady_state_gain(void **state)
{
    /* the shared covariance converges to the Riccati fixed point; for
     * Q/R = 1e-2 the cv gains are (0.3687, 0.0795) (scalar iteration in
     * double, independent of the filter) */
    qf_kalman f = make(QF_KALMAN_CV, 1e-3f, 1e-1f, 0.0f);
    qf_pose out;
    for (int i = 0; i < 400; i++) {
        qf_sample in = tu_sample((int64_t)i * STEP_NS, motion(i));
        qf_kalman_step(&f, &in, &out);
    }
    double R = 0.1, Q = 1e-3, p00 = R, p01 = 0, p11 = R, k0 = 0, k1 = 0;
    for (int i = 0; i < 5000; i++) {
        double a00 = p00 + 2 * p01 + p11 + Q, a01 = p01 + p11, a11 = p11 + Q;
        k0 = a00 / (a00 + R);
        k1 = a01 / (a00 + R);
        p00 = a00 - k0 * a00;
        p01 = a01 - k0 * a01;
        p11 = a11 - k1 * a01;
    }
    assert_float_equal(k0, 0.3687, 1e-4);
    assert_float_equal(k1, 0.0795, 1e-4);
    assert_float_equal(f.P[0], p00, 1e-6);
    assert_float_equal(f.P[1], p01, 1e-6);
    assert_float_equal(f.P[2], p11, 1e-6);
}

static void test_converges_and_smooths(void **state)
{
    /* constant rotation rate with noise: the cv filter locks on (no ramp lag)
     * and its error is below the measurement noise */
    const double rate = 0.01;
    uint64_t seed = 12345;
    for (int model = 0; model < 2; model++) {
        qf_kalman f = make((qf_kalman_model)model, 1e-3f, 1e-1f, 0.0f);
        double err_in = 0, err_out = 0;
        for (int i = 0; i < 2000; i++) {
            qf_quat truth = tu_axis_angle(1, 2, 3, rate * i);
            qf_quat noise = tu_axis_angle(tu_rand(&seed) - 0.5, tu_rand(&seed) - 0.5,
                                          tu_rand(&seed) - 0.5, 0.004 * (tu_rand(&seed) - 0.5));
            qf_sample in = tu_sample((int64_t)i * STEP_NS, qf_quat_mul(truth, noise));
            qf_pose out;
            assert_int_equal(qf_kalman_step(&f, &in, &out), QF_OK);
            if (i >= 500) {
                err_in += tu_angle(in.q, truth) * tu_angle(in.q, truth);
                err_out += tu_angle(out.q, truth) * tu_angle(out.q, truth);
            }
        }
        assert_true(err_out < 0.6 * err_in);
    }
    /* noise-free ramp: converges to the input */
    qf_kalman f = make(QF_KALMAN_CV, 1e-3f, 1e-1f, 0.0f);
    qf_pose out;
    for (int i = 0; i < 400; i++) {
        qf_sample in = tu_sample((int64_t)i * STEP_NS, tu_axis_angle(1, 2, 3, rate * i));
        qf_kalman_step(&f, &in, &out);
    }
    assert_true(tu_angle(out.q, tu_axis_angle(1, 2, 3, rate * 399)) < 1e-4);
}

static void test_model_prediction_tau(void **state)
{
    const double rate = 0.01;
    const float taus[] = {1.0f, 2.5f, 4.0f};
    for (int model = 0; model < 2; model++) {
        for (int t = 0; t < 3; t++) {
            qf_kalman f = make((qf_kalman_model)model, 1e-3f, 1e-1f, taus[t]);
            qf_pose out;
            for (int i = 0; i < 600; i++) {
                qf_sample in = tu_sample((int64_t)i * STEP_NS, tu_axis_angle(1, 2, 3, rate * i));
                qf_kalman_step(&f, &in, &out);
            }
            qf_quat expect = tu_axis_angle(1, 2, 3, rate * (599 + taus[t]));
            assert_true(tu_angle(out.q, expect) < 2e-4);
        }
    }
}

/* The shared restart rules are in test_chain.c; what is Kalman's own: a
 * restart starts the covariance again from the measurement variance. */
static void test_restart_resets_covariance(void **state)
{
    qf_kalman f = make(QF_KALMAN_CV, 1e-3f, 1e-1f, 1.0f);
    qf_pose out;
    for (int i = 0; i < 30; i++) {
        qf_sample in = tu_sample((int64_t)i * STEP_NS, motion(3 * i));
        qf_kalman_step(&f, &in, &out);
    }
    assert_true(f.P[0] < 0.1f); /* converged below the initial value */
    qf_quat far = qf_quat_mul(motion(87), tu_axis_angle(1, 0, 0, 1.8));
    qf_sample in = tu_sample(30 * (int64_t)STEP_NS, far);
    assert_int_equal(qf_kalman_step(&f, &in, &out), QF_RESET_JUMP);
    assert_float_equal(f.P[0], 0.1f, 0.0f);
}

static void test_positions(void **state)
{
    /* constant acceleration: the ca model tracks it without lag, cv lags */
    qf_quat q = tu_axis_angle(0, 1, 0, 0.3);
    qf_vec3 p0 = {1.0f, -2.0f, 0.5f};
    const double acc = 1e-4, vel = 0.002;
    double err[2];
    for (int model = 0; model < 2; model++) {
        qf_kalman f = make((qf_kalman_model)model, 1e-2f, 1e-2f, 0.0f);
        qf_pose out;
        for (int i = 0; i < 5; i++) { /* orientation only first */
            qf_sample in = tu_sample((int64_t)i * STEP_NS, q);
            qf_kalman_step(&f, &in, &out);
            assert_float_equal(out.p.x, 0.0f, 0.0f);
        }
        double x = 0;
        for (int i = 5; i < 400; i++) {
            double n = i - 5;
            x = vel * n + 0.5 * acc * n * n;
            qf_sample in = tu_sample((int64_t)i * STEP_NS, q);
            in.flags = QF_SAMPLE_POSITION;
            in.p = (qf_vec3){p0.x + (float)x, p0.y, p0.z - (float)x};
            assert_int_equal(qf_kalman_step(&f, &in, &out), QF_OK);
            if (i == 5) assert_memory_equal(&out.p, &in.p, sizeof in.p); /* position start */
        }
        err[model] = fabs(out.p.x - (p0.x + x));
        assert_float_equal(out.p.z + out.p.x, p0.z + p0.x, 1e-4); /* same gains per axis */
        assert_float_equal(out.p.y, p0.y, 1e-6);
    }
    assert_true(err[QF_KALMAN_CA] < 1e-3);
    assert_true(err[QF_KALMAN_CV] > 10 * err[QF_KALMAN_CA]);
    /* huge positions never give a non-finite output or state */
    qf_kalman g = make(QF_KALMAN_CA, 1e-3f, 1e-3f, 64.0f);
    for (int i = 0; i < 30; i++) {
        qf_sample s = tu_sample((int64_t)i * STEP_NS, q);
        s.flags = QF_SAMPLE_POSITION;
        s.p = (qf_vec3){(i % 2 ? 1 : -1) * 3.0e38f, 0, 0};
        qf_pose out;
        qf_kalman_step(&g, &s, &out);
        assert_pose_finite(&out);
        assert_true(isfinite(g.pq[0]) && isfinite(g.pv[0]) && isfinite(g.pa[0]));
    }
}

static void test_bad_settings(void **state)
{
    qf_kalman f;
    qf_kalman_settings s;
    const float bad_noise[] = {0.0f, -1e-3f, NAN, INFINITY, 1e-13f, 1e13f};
    for (int k = 0; k < 6; k++) {
        s = qf_kalman_defaults;
        s.process = bad_noise[k];
        assert_int_equal(qf_kalman_init(&f, &s), QF_ERR_PARAM);
        s = qf_kalman_defaults;
        s.measure = bad_noise[k];
        assert_int_equal(qf_kalman_init(&f, &s), QF_ERR_PARAM);
    }
    const float bad_tau[] = {-0.5f, 64.5f, NAN};
    for (int k = 0; k < 3; k++) {
        s = qf_kalman_defaults;
        s.tau = bad_tau[k];
        assert_int_equal(qf_kalman_init(&f, &s), QF_ERR_PARAM);
    }
    s = qf_kalman_defaults;
    s.model = (qf_kalman_model)2;
    assert_int_equal(qf_kalman_init(&f, &s), QF_ERR_PARAM);
    s = qf_kalman_defaults;
    s.guard.max_jump_rad = 4.0f;
    assert_int_equal(qf_kalman_init(&f, &s), QF_ERR_PARAM);
    assert_int_equal(qf_kalman_init(NULL, NULL), QF_ERR_NULL);
    assert_int_equal(qf_kalman_init(&f, NULL), QF_OK);
    qf_sample in = tu_sample(0, QF_QUAT_IDENTITY);
    qf_pose out;
    assert_int_equal(qf_kalman_step(&f, NULL, &out), QF_ERR_NULL);
    assert_int_equal(qf_kalman_step(NULL, &in, &out), QF_ERR_NULL);
    qf_kalman_reset(NULL);

    s = qf_kalman_defaults;
    assert_int_equal(qf_kalman_set(&s, "model", "ca"), QF_OK);
    assert_int_equal(qf_kalman_set(&s, "process", "0.02"), QF_OK);
    assert_int_equal(qf_kalman_set(&s, "measure", "1"), QF_OK);
    assert_int_equal(qf_kalman_set(&s, "tau", "1.5"), QF_OK);
    assert_int_equal(s.model, QF_KALMAN_CA);
    assert_float_equal(s.process, 0.02f, 0.0f);
    assert_float_equal(s.measure, 1.0f, 0.0f);
    assert_float_equal(s.tau, 1.5f, 0.0f);
    assert_int_equal(qf_kalman_set(&s, "model", "cv"), QF_OK);
    assert_int_equal(s.model, QF_KALMAN_CV);
    qf_kalman_settings keep = s;
    const char *bad[][2] = {{"model", "ct"},   {"model", ""},      {"process", "0"},
                            {"process", "-1"}, {"process", "nan"}, {"process", "1e-3 "},
                            {"measure", "0"},  {"measure", "inf"}, {"measure", "1e20"},
                            {"tau", "-0.1"},   {"tau", "100"},     {"tau", "x"},
                            {"Q", "1e-3"},     {"alpha", "0.3"}};
    for (int k = 0; k < 14; k++) {
        assert_int_equal(qf_kalman_set(&s, bad[k][0], bad[k][1]), QF_ERR_PARAM);
        assert_memory_equal(&s, &keep, sizeof s);
    }
    assert_int_equal(qf_kalman_set(NULL, "tau", "1"), QF_ERR_NULL);
}

static void test_chain_by_name(void **state)
{
    qf_config c;
    qf_family fam;
    assert_int_equal(qf_family_from_name("kalman", &fam), QF_OK);
    assert_string_equal(qf_family_name(fam), "kalman");
    assert_int_equal(qf_config_defaults(&c, QF_FILTER_NONE), QF_OK);
    size_t err = 0;
    assert_int_equal(qf_config_parse(&c, "kalman model=ca process=0.002 measure=0.05 tau=1", &err),
                     QF_OK);
    assert_int_equal(c.family, QF_FILTER_KALMAN);
    assert_int_equal(c.s.kalman.model, QF_KALMAN_CA);
    assert_int_equal(qf_config_parse(&c, "kalman measure=-1", &err), QF_ERR_PARAM);
    assert_int_equal(err, 7);
    assert_int_equal(qf_config_parse(&c, "kalman model=ca process=0.002 measure=0.05 tau=1", &err),
                     QF_OK);
    qf_chain ch;
    assert_int_equal(qf_chain_init(&ch, &c), QF_OK);
    qf_kalman f = make(QF_KALMAN_CA, 0.002f, 0.05f, 1.0f);
    for (int i = 0; i < 50; i++) {
        qf_sample in = tu_sample((int64_t)i * STEP_NS, motion(3 * i));
        qf_pose a, b;
        assert_int_equal(qf_chain_step(&ch, &in, &a), qf_kalman_step(&f, &in, &b));
        assert_memory_equal(&a, &b, sizeof a);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults_documented),
        cmocka_unit_test(test_constant_input_constant_output),
        cmocka_unit_test(test_first_update_by_hand),
        cmocka_unit_test(test_steady_state_gain),
        cmocka_unit_test(test_converges_and_smooths),
        cmocka_unit_test(test_model_prediction_tau),
        cmocka_unit_test(test_restart_resets_covariance),
        cmocka_unit_test(test_positions),
        cmocka_unit_test(test_bad_settings),
        cmocka_unit_test(test_chain_by_name),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
