/* SPDX-License-Identifier: MIT */
#include <string.h>

#include "testutil.h"

#define MS 1000000LL
#define PI 3.14159265358979323846

static qf_epfir make(const char *kernel, int future)
{
    qf_epfir_settings s = qf_epfir_defaults;
    if (kernel) assert_int_equal(qf_epfir_set(&s, "kernel", kernel), QF_OK);
    s.future = future;
    qf_epfir f;
    assert_int_equal(qf_epfir_init(&f, &s), QF_OK);
    return f;
}

static void smooth_sequence(qf_quat *q, int n, double rate)
{
    for (int i = 0; i < n; i++)
        q[i] = tu_axis_angle(1, 2, -1, rate * i + 0.3 * sin(0.2 * i));
}

/* normalise(sum a_k q_k) in double over the window padded with q[0] */
static qf_quat reference(const qf_quat *q, int c, const float *a, int n, int past)
{
    double s[4] = {0, 0, 0, 0};
    for (int k = 0; k < n; k++) {
        int j = c - past + k < 0 ? 0 : c - past + k;
        s[0] += a[k] * (double)q[j].w, s[1] += a[k] * (double)q[j].x;
        s[2] += a[k] * (double)q[j].y, s[3] += a[k] * (double)q[j].z;
    }
    double m = sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2] + s[3] * s[3]);
    qf_quat r = {(float)(s[0] / m), (float)(s[1] / m), (float)(s[2] / m), (float)(s[3] / m)};
    return r;
}

static void test_defaults_and_null(void **state)
{
    qf_epfir f;
    assert_int_equal(qf_epfir_init(&f, NULL), QF_OK);
    assert_int_equal(f.fir.past, 2);
    assert_int_equal(f.fir.future, 2);
    assert_int_equal(qf_epfir_init(NULL, NULL), QF_ERR_NULL);
    qf_pose out;
    assert_int_equal(qf_epfir_step(&f, NULL, &out), QF_ERR_NULL);
    assert_int_equal(qf_epfir_set(NULL, "future", "1"), QF_ERR_NULL);
}

static void test_matches_normalised_sum(void **state)
{
    enum { N = 120 };
    qf_quat seq[N];
    smooth_sequence(seq, N, 0.03);
    const char *kernels[] = {"1,4,6,4,1", "1,6,15,20,15", "1,1,1,1", "2"};
    const int futures[] = {-1, 1, 0, -1};
    for (int k = 0; k < 4; k++) {
        qf_epfir f = make(kernels[k], futures[k]);
        for (int i = 0; i < N; i++) {
            qf_sample in = tu_sample((i + 1) * MS, seq[i]);
            qf_pose out;
            assert_int_equal(qf_epfir_step(&f, &in, &out), i + 1 < f.fir.n ? QF_WARMUP : QF_OK);
            qf_quat want = reference(seq, i - f.fir.future, f.a, f.fir.n, f.fir.past);
            assert_true(tu_angle(out.q, want) < 1e-6);
            assert_float_equal(qf_quat_norm(out.q), 1.0, 1e-6);
        }
    }
}

static void test_delay_is_r(void **state)
{
    enum { N = 30 };
    qf_quat seq[N];
    smooth_sequence(seq, N, 0.05);
    qf_epfir f = make("0,0,0,1,0", 1);
    for (int i = 0; i < N; i++) {
        qf_sample in = tu_sample((i + 1) * MS, seq[i]);
        qf_pose out;
        qf_epfir_step(&f, &in, &out);
        assert_true(tu_angle(out.q, seq[i < 1 ? 0 : i - 1]) < 1e-6);
    }
}

static void test_degenerate_sum_emits_centre(void **state)
{
    /* a = (1, -1, 1): q0 - q1 + q2 = 0 for quaternions 60 degrees apart on
     * one great circle; allow such steps through the guard */
    qf_epfir_settings s = qf_epfir_defaults;
    assert_int_equal(qf_epfir_set(&s, "kernel", "1,-1,1"), QF_OK);
    s.guard.max_jump_rad = 3.0f;
    qf_epfir f;
    assert_int_equal(qf_epfir_init(&f, &s), QF_OK);
    qf_pose out;
    for (int i = 0; i < 3; i++) {
        qf_quat q = {(float)cos(i * PI / 3), (float)sin(i * PI / 3), 0, 0};
        qf_sample in = tu_sample((i + 1) * MS, q);
        assert_int_equal(qf_epfir_step(&f, &in, &out), i < 2 ? QF_WARMUP : QF_OK);
    }
    qf_quat centre = {0.5f, (float)sin(PI / 3), 0, 0};
    assert_true(tu_angle(out.q, centre) < 1e-6);
    assert_pose_finite(&out);
}

static void test_bad_settings(void **state)
{
    qf_epfir f;
    qf_epfir_settings s = qf_epfir_defaults;
    s.length = 0;
    assert_int_equal(qf_epfir_init(&f, &s), QF_ERR_PARAM);
    s = qf_epfir_defaults;
    s.future = 7;
    assert_int_equal(qf_epfir_init(&f, &s), QF_ERR_PARAM);
    s = qf_epfir_defaults;
    assert_int_equal(qf_epfir_set(&s, "kernel", "1,-1"), QF_OK);
    assert_int_equal(qf_epfir_init(&f, &s), QF_ERR_PARAM);
    assert_int_equal(qf_epfir_set(&s, "kernel", "1,x"), QF_ERR_PARAM);
    assert_int_equal(qf_epfir_set(&s, "binomial", "2"), QF_OK);
    assert_int_equal(qf_epfir_init(&f, &s), QF_OK);
    assert_int_equal(f.fir.n, 3);
}

static void test_positions(void **state)
{
    qf_epfir f = make("1,2,1", -1);
    qf_pose out;
    for (int i = 0; i < 10; i++) {
        qf_sample in = tu_sample((i + 1) * MS, QF_QUAT_IDENTITY);
        in.flags = QF_SAMPLE_POSITION;
        in.p = (qf_vec3){(float)i, 2.0f, -1.0f};
        qf_epfir_step(&f, &in, &out);
        /* p_{i-1} for linear motion once the window is real; (3 p0 + p1)/4 at i = 1 */
        double want = i == 0 ? 0 : i == 1 ? 0.25 : i - 1;
        assert_float_equal(out.p.x, want, 1e-6);
        assert_float_equal(out.p.y, 2.0, 1e-6);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults_and_null),
        cmocka_unit_test(test_matches_normalised_sum),
        cmocka_unit_test(test_delay_is_r),
        cmocka_unit_test(test_degenerate_sum_emits_centre),
        cmocka_unit_test(test_bad_settings),
        cmocka_unit_test(test_positions),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
