/* SPDX-License-Identifier: MIT */
/* The fast small-angle log/exp (src/quat_fast.h) against double-precision
 * libm over their range, across the switch-over and outside it. */
#include "testutil.h"
#include "quat_fast.h"

static void test_log_small(void **state)
{
    uint64_t rs = 17;
    for (int i = 0; i < 20000; i++) {
        double half = 0.3 * tu_rand(&rs); /* up to 0.3 rad: both paths */
        double ax = tu_rand(&rs) - 0.5, ay = tu_rand(&rs) - 0.5, az = tu_rand(&rs) - 0.5;
        double n = sqrt(ax * ax + ay * ay + az * az);
        qf_quat q = tu_axis_angle(ax, ay, az, 2 * half);
        qf_vec3 v = qfi_log_small(q);
        assert_float_equal(v.x, ax / n * half, 2e-7);
        assert_float_equal(v.y, ay / n * half, 2e-7);
        assert_float_equal(v.z, az / n * half, 2e-7);
    }
    /* w < 0 (the long way round) takes the general path: shortest arc */
    qf_quat q = {-0.99f, 0.141067f, 0, 0};
    qf_vec3 v = qfi_log_small(q), ref = qfi_log(q);
    assert_float_equal(v.x, ref.x, 0.0);
    assert_true(v.x < 0);
    q = (qf_quat){1, 0, 0, 0};
    v = qfi_log_small(q);
    assert_true(v.x == 0 && v.y == 0 && v.z == 0);
}

static void test_exp_small(void **state)
{
    uint64_t rs = 23;
    for (int i = 0; i < 20000; i++) {
        double a = 0.3 * tu_rand(&rs);
        double ax = tu_rand(&rs) - 0.5, ay = tu_rand(&rs) - 0.5, az = tu_rand(&rs) - 0.5;
        double n = sqrt(ax * ax + ay * ay + az * az);
        qf_vec3 v = {(float)(ax / n * a), (float)(ay / n * a), (float)(az / n * a)};
        double av = sqrt((double)v.x * v.x + (double)v.y * v.y + (double)v.z * v.z);
        double k = av > 0 ? sin(av) / av : 1;
        qf_quat q = qfi_exp_small(v);
        assert_float_equal(q.w, cos(av), 1.5e-7);
        assert_float_equal(q.x, v.x * k, 1.5e-7);
        assert_float_equal(q.y, v.y * k, 1.5e-7);
        assert_float_equal(q.z, v.z * k, 1.5e-7);
    }
    qf_vec3 z = {0, 0, 0};
    qf_quat q = qfi_exp_small(z);
    assert_true(q.w == 1 && q.x == 0);
    /* non-finite input goes to the general kernel, whatever it does */
    qf_vec3 bad = {NAN, 0, 0};
    qf_quat qb = qfi_exp_small(bad), qr = qfi_exp(bad);
    assert_memory_equal(&qb, &qr, sizeof qb);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_log_small),
        cmocka_unit_test(test_exp_small),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
