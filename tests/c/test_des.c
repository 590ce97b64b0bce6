/* SPDX-License-Identifier: MIT */
/* Predictive double exponential smoothing (src/des.c, docs/filters.md). */
#include <string.h>

#include "testutil.h"

#define STEP_NS 8333333 /* 120 Hz */

static qf_des make(float alpha, float tau, qf_interp interp)
{
    qf_des_settings s = qf_des_defaults;
    s.alpha = alpha;
    s.tau = tau;
    s.interp = interp;
    qf_des f;
    assert_int_equal(qf_des_init(&f, &s), QF_OK);
    return f;
}

/* Smooth head-like motion: a slowly wandering axis, rate up to ~1 rad/s. */
static qf_quat motion(int i)
{
    double t = i / 120.0;
    return tu_axis_angle(1.0, 0.5 * sin(0.7 * t), 0.3 * cos(0.4 * t), 0.8 * sin(1.1 * t));
}

/* Double-precision reference of docs/filters.md for the components of a
 * sequence (no guard events), returning the normalised lo/hi predictions. */
typedef struct ref_des {
    double s[4], s2[4];
} ref_des;

static void ref_predict(const ref_des *r, double gain, double out[4])
{
    double n = 0;
    for (int c = 0; c < 4; c++) {
        out[c] = r->s[c] + gain * (r->s[c] - r->s2[c]);
        n += out[c] * out[c];
    }
    for (int c = 0; c < 4; c++)
        out[c] /= sqrt(n);
}

static void test_defaults_documented(void **state)
{
    assert_float_equal(qf_des_defaults.alpha, 0.3f, 0.0f);
    assert_float_equal(qf_des_defaults.tau, 1.0f, 0.0f);
    assert_int_equal(qf_des_defaults.interp, QF_INTERP_SLERP);
    qf_des f;
    assert_int_equal(qf_des_init(&f, NULL), QF_OK);
    assert_float_equal(f.settings.alpha, 0.3f, 0.0f);
}

static void test_constant_input_constant_output(void **state)
{
    const float taus[] = {0.0f, 1.0f, 1.5f, 3.25f, 64.0f};
    qf_quat q = tu_axis_angle(0.2, -1, 0.4, 2.0);
    for (int t = 0; t < 5; t++) {
        for (int interp = 0; interp < 2; interp++) {
            qf_des f = make(0.3f, taus[t], (qf_interp)interp);
            for (int i = 0; i < 50; i++) {
                qf_sample in = tu_sample((int64_t)i * STEP_NS, q);
                qf_pose out;
                assert_int_equal(qf_des_step(&f, &in, &out), QF_OK); /* W = 1 */
                assert_true(tu_angle(out.q, q) < 1e-6);
            }
        }
    }
}

static void test_known_values_against_reference(void **state)
{
    const float alpha = 0.25f, tau = 1.75f;
    qf_des fs = make(alpha, tau, QF_INTERP_SLERP), fl = make(alpha, tau, QF_INTERP_LERP);
    ref_des r;
    double k = alpha / (1.0 - alpha), rho = 0.75;
    double max_s = 0, max_l = 0;
    for (int i = 0; i < 400; i++) {
        qf_quat q = motion(3 * i); /* 40 Hz: more motion per sample */
        double z[4] = {q.w, q.x, q.y, q.z};
        if (i == 0) {
            for (int c = 0; c < 4; c++)
                r.s[c] = r.s2[c] = z[c];
        } else {
            for (int c = 0; c < 4; c++) {
                r.s[c] = alpha * z[c] + (1 - alpha) * r.s[c];
                r.s2[c] = alpha * r.s[c] + (1 - alpha) * r.s2[c];
            }
        }
        double lo[4], hi[4], le[4], n = 0;
        ref_predict(&r, 1 + 1 * k, lo);
        ref_predict(&r, 1 + 2 * k, hi);
        for (int c = 0; c < 4; c++) {
            le[c] = (1 - rho) * lo[c] + rho * hi[c];
            n += le[c] * le[c];
        }
        qf_quat qlerp = {(float)(le[0] / sqrt(n)), (float)(le[1] / sqrt(n)),
                         (float)(le[2] / sqrt(n)), (float)(le[3] / sqrt(n))};
        /* slerp in double: angle between lo and hi, then the sine formula */
        double d = lo[0] * hi[0] + lo[1] * hi[1] + lo[2] * hi[2] + lo[3] * hi[3];
        double th = acos(d > 1 ? 1 : d), sl[4];
        for (int c = 0; c < 4; c++)
            sl[c] = th < 1e-12 ? lo[c]
                               : (sin((1 - rho) * th) * lo[c] + sin(rho * th) * hi[c]) / sin(th);
        qf_quat qslerp = {(float)sl[0], (float)sl[1], (float)sl[2], (float)sl[3]};
        qf_sample in = tu_sample((int64_t)i * STEP_NS, q);
        qf_pose os, ol;
        assert_int_equal(qf_des_step(&fs, &in, &os), QF_OK);
        assert_int_equal(qf_des_step(&fl, &in, &ol), QF_OK);
        double es = tu_angle(os.q, qslerp), el = tu_angle(ol.q, qlerp);
        if (es > max_s) max_s = es;
        if (el > max_l) max_l = el;
    }
    assert_true(max_s < 2e-6);
    assert_true(max_l < 2e-6);
}

static void test_predicts_ahead_on_constant_rate(void **state)
{
    /* constant rotation rate 0.01 rad/sample about a fixed axis: after the
     * start-up the prediction tau samples ahead lands on sample i + tau */
    const double rate = 0.01;
    const float taus[] = {0.0f, 1.0f, 2.5f, 4.0f};
    for (int t = 0; t < 4; t++) {
        qf_des f = make(0.3f, taus[t], QF_INTERP_SLERP);
        qf_pose out;
        for (int i = 0; i < 200; i++) {
            qf_sample in = tu_sample((int64_t)i * STEP_NS, tu_axis_angle(1, 2, 3, rate * i));
            assert_int_equal(qf_des_step(&f, &in, &out), QF_OK);
        }
        qf_quat expect = tu_axis_angle(1, 2, 3, rate * (199 + taus[t]));
        /* chord-vs-arc bias of the linear trend: well below 1 % of the step */
        assert_true(tu_angle(out.q, expect) < 1e-4);
        if (taus[t] > 0) assert_true(tu_angle(out.q, tu_axis_angle(1, 2, 3, rate * 199)) > 0.009);
    }
}

static void test_slerp_equals_lerp_for_whole_tau(void **state)
{
    const float taus[] = {0.0f, 1.0f, 2.0f, 7.0f};
    for (int t = 0; t < 4; t++) {
        qf_des fs = make(0.2f, taus[t], QF_INTERP_SLERP), fl = make(0.2f, taus[t], QF_INTERP_LERP);
        for (int i = 0; i < 300; i++) {
            qf_sample in = tu_sample((int64_t)i * STEP_NS, motion(4 * i));
            qf_pose a, b;
            qf_des_step(&fs, &in, &a);
            qf_des_step(&fl, &in, &b);
            assert_memory_equal(&a, &b, sizeof a);
        }
    }
}

static void test_slerp_close_to_lerp_for_fractional_tau(void **state)
{
    qf_des fs = make(0.3f, 2.5f, QF_INTERP_SLERP), fl = make(0.3f, 2.5f, QF_INTERP_LERP);
    double max = 0, max_step = 0;
    for (int i = 0; i < 600; i++) {
        qf_sample in = tu_sample((int64_t)i * STEP_NS, motion(4 * i));
        qf_pose a, b;
        qf_des_step(&fs, &in, &a);
        qf_des_step(&fl, &in, &b);
        double e = tu_angle(a.q, b.q);
        if (e > max) max = e;
        if (i > 0) {
            double s = tu_angle(motion(4 * i), motion(4 * i - 4));
            if (s > max_step) max_step = s;
        }
    }
    assert_true(max > 0.0);             /* they do differ ... */
    assert_true(max < 1e-3 * max_step); /* ... by far less than the motion per sample */
}

static void test_positions(void **state)
{
    /* constant velocity: Brown's double smoothing tracks ramps without lag,
     * so the output converges to p_i + tau v */
    const float tau = 2.5f;
    qf_des f = make(0.3f, tau, QF_INTERP_SLERP);
    qf_pose out;
    qf_quat q = tu_axis_angle(0, 1, 0, 0.3);
    for (int i = 0; i < 10; i++) { /* orientation only first: p stays zero */
        qf_sample in = tu_sample((int64_t)i * STEP_NS, q);
        qf_des_step(&f, &in, &out);
        assert_float_equal(out.p.x, 0.0f, 0.0f);
    }
    qf_vec3 p0 = {1.0f, -2.0f, 0.5f}, v = {0.01f, 0.002f, -0.005f};
    for (int i = 10; i < 200; i++) {
        qf_sample in = tu_sample((int64_t)i * STEP_NS, q);
        in.flags = QF_SAMPLE_POSITION;
        in.p = (qf_vec3){p0.x + v.x * (i - 10), p0.y + v.y * (i - 10), p0.z + v.z * (i - 10)};
        assert_int_equal(qf_des_step(&f, &in, &out), QF_OK);
        if (i == 10) assert_memory_equal(&out.p, &in.p, sizeof in.p); /* position start */
    }
    double n = 189 + tau;
    assert_float_equal(out.p.x, p0.x + v.x * n, 1e-4);
    assert_float_equal(out.p.y, p0.y + v.y * n, 1e-4);
    assert_float_equal(out.p.z, p0.z + v.z * n, 1e-4);
    /* samples without position repeat the last one: the filter settles on it */
    for (int i = 200; i < 400; i++) {
        qf_sample in = tu_sample((int64_t)i * STEP_NS, q);
        assert_int_equal(qf_des_step(&f, &in, &out), QF_OK);
    }
    assert_float_equal(out.p.x, p0.x + v.x * 189, 1e-5);
    assert_float_equal(out.p.z, p0.z + v.z * 189, 1e-5);
    /* huge positions never give a non-finite output or state */
    qf_des g = make(0.9f, 64.0f, QF_INTERP_SLERP);
    for (int i = 0; i < 20; i++) {
        qf_sample s = tu_sample((int64_t)i * STEP_NS, q);
        s.flags = QF_SAMPLE_POSITION;
        s.p = (qf_vec3){(i % 2 ? 1 : -1) * 3.0e38f, 0, 0};
        qf_des_step(&g, &s, &out);
        assert_pose_finite(&out);
        assert_true(isfinite(g.sp[0]) && isfinite(g.sp2[0]));
    }
}

static void test_bad_settings(void **state)
{
    qf_des f;
    qf_des_settings s = qf_des_defaults;
    const float bad_alpha[] = {0.0f, 1.0f, -0.1f, 1.5f, NAN, INFINITY};
    for (int k = 0; k < 6; k++) {
        s = qf_des_defaults;
        s.alpha = bad_alpha[k];
        assert_int_equal(qf_des_init(&f, &s), QF_ERR_PARAM);
    }
    const float bad_tau[] = {-0.01f, 64.01f, NAN, -INFINITY};
    for (int k = 0; k < 4; k++) {
        s = qf_des_defaults;
        s.tau = bad_tau[k];
        assert_int_equal(qf_des_init(&f, &s), QF_ERR_PARAM);
    }
    s = qf_des_defaults;
    s.interp = (qf_interp)7;
    assert_int_equal(qf_des_init(&f, &s), QF_ERR_PARAM);
    s = qf_des_defaults;
    s.guard.unit_tolerance = 2.0f;
    assert_int_equal(qf_des_init(&f, &s), QF_ERR_PARAM);
    assert_int_equal(qf_des_init(NULL, NULL), QF_ERR_NULL);
    qf_sample in = tu_sample(0, QF_QUAT_IDENTITY);
    qf_pose out;
    assert_int_equal(qf_des_init(&f, NULL), QF_OK);
    assert_int_equal(qf_des_step(&f, &in, NULL), QF_ERR_NULL);
    assert_int_equal(qf_des_step(NULL, &in, &out), QF_ERR_NULL);
    qf_des_reset(NULL);

    /* textual keys */
    s = qf_des_defaults;
    assert_int_equal(qf_des_set(&s, "alpha", "0.15"), QF_OK);
    assert_int_equal(qf_des_set(&s, "tau", "2.5"), QF_OK);
    assert_int_equal(qf_des_set(&s, "interp", "lerp"), QF_OK);
    assert_float_equal(s.alpha, 0.15f, 0.0f);
    assert_float_equal(s.tau, 2.5f, 0.0f);
    assert_int_equal(s.interp, QF_INTERP_LERP);
    assert_int_equal(qf_des_set(&s, "interp", "slerp"), QF_OK);
    assert_int_equal(s.interp, QF_INTERP_SLERP);
    qf_des_settings keep = s;
    const char *bad[][2] = {{"alpha", "0"},      {"alpha", "1"},  {"alpha", "nan"},
                            {"alpha", "0.3x"},   {"alpha", ""},   {"tau", "-1"},
                            {"tau", "65"},       {"tau", "inf"},  {"interp", "cubic"},
                            {"interp", "SLERP"}, {"beta", "0.3"}, {"", "1"}};
    for (int k = 0; k < 12; k++) {
        assert_int_equal(qf_des_set(&s, bad[k][0], bad[k][1]), QF_ERR_PARAM);
        assert_memory_equal(&s, &keep, sizeof s);
    }
    assert_int_equal(qf_des_set(NULL, "alpha", "0.3"), QF_ERR_NULL);
    assert_int_equal(qf_des_set(&s, "alpha", NULL), QF_ERR_NULL);
}

static void test_chain_by_name(void **state)
{
    qf_config c;
    qf_family fam;
    assert_int_equal(qf_family_from_name("des", &fam), QF_OK);
    assert_string_equal(qf_family_name(fam), "des");
    assert_int_equal(qf_config_defaults(&c, QF_FILTER_NONE), QF_OK);
    size_t err = 0;
    assert_int_equal(qf_config_parse(&c, "des alpha=0.2 tau=1.5 interp=lerp", &err), QF_OK);
    assert_int_equal(c.family, QF_FILTER_DES);
    assert_float_equal(c.s.des.alpha, 0.2f, 0.0f);
    assert_int_equal(c.s.des.interp, QF_INTERP_LERP);
    assert_int_equal(qf_config_parse(&c, "des alpha=2", &err), QF_ERR_PARAM);
    assert_int_equal(err, 4);
    /* the chain gives the family's output */
    assert_int_equal(qf_config_parse(&c, "des alpha=0.2 tau=1.5 interp=lerp", &err), QF_OK);
    qf_chain ch;
    assert_int_equal(qf_chain_init(&ch, &c), QF_OK);
    qf_des f = make(0.2f, 1.5f, QF_INTERP_LERP);
    for (int i = 0; i < 50; i++) {
        qf_sample in = tu_sample((int64_t)i * STEP_NS, motion(3 * i));
        qf_pose a, b;
        assert_int_equal(qf_chain_step(&ch, &in, &a), qf_des_step(&f, &in, &b));
        assert_memory_equal(&a, &b, sizeof a);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults_documented),
        cmocka_unit_test(test_constant_input_constant_output),
        cmocka_unit_test(test_known_values_against_reference),
        cmocka_unit_test(test_predicts_ahead_on_constant_rate),
        cmocka_unit_test(test_slerp_equals_lerp_for_whole_tau),
        cmocka_unit_test(test_slerp_close_to_lerp_for_fractional_tau),
        cmocka_unit_test(test_positions),
        cmocka_unit_test(test_bad_settings),
        cmocka_unit_test(test_chain_by_name),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
