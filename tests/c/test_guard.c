#include "testutil.h"

static void test_first_sample_starts(void **state)
{
    qf_guard g;
    assert_int_equal(qf_guard_init(&g, NULL), QF_OK);
    qf_sample in = tu_sample(1000, tu_axis_angle(0, 0, 1, 0.3)), out;
    assert_int_equal(qf_guard_admit(&g, &in, &out), QF_WARMUP);
    in.t_ns = 2000;
    assert_int_equal(qf_guard_admit(&g, &in, &out), QF_OK);
}

static void test_rejections_leave_state(void **state)
{
    qf_guard g;
    qf_guard_init(&g, NULL);
    qf_sample in = tu_sample(1000, QF_QUAT_IDENTITY), out;
    qf_guard_admit(&g, &in, &out);
    qf_guard before = g;
    qf_sample bad = in;
    bad.t_ns = 2000;
    bad.q.x = NAN;
    assert_int_equal(qf_guard_admit(&g, &bad, &out), QF_REJECT_NONFINITE);
    bad.q = (qf_quat){0, 0, 0, 0};
    assert_int_equal(qf_guard_admit(&g, &bad, &out), QF_REJECT_ZERO);
    bad.q = (qf_quat){1.2f, 0, 0, 0};
    assert_int_equal(qf_guard_admit(&g, &bad, &out), QF_REJECT_NONUNIT);
    bad = in; /* repeated timestamp */
    assert_int_equal(qf_guard_admit(&g, &bad, &out), QF_REJECT_TIME);
    bad.t_ns = 999; /* backwards */
    assert_int_equal(qf_guard_admit(&g, &bad, &out), QF_REJECT_TIME);
    bad.t_ns = 3000;
    bad.flags = QF_SAMPLE_LOST;
    assert_int_equal(qf_guard_admit(&g, &bad, &out), QF_REJECT_LOST);
    bad.flags = QF_SAMPLE_POSITION;
    bad.p.y = INFINITY;
    assert_int_equal(qf_guard_admit(&g, &bad, &out), QF_REJECT_NONFINITE);
    assert_memory_equal(&before, &g, sizeof g);
}

static void test_normalise_and_sign(void **state)
{
    qf_guard g;
    qf_guard_init(&g, NULL);
    qf_quat q = tu_axis_angle(1, 2, 3, 0.5);
    qf_sample in = tu_sample(1, q), out;
    qf_guard_admit(&g, &in, &out);
    in.t_ns = 2;
    in.q = (qf_quat){-1.03f * q.w, -1.03f * q.x, -1.03f * q.y, -1.03f * q.z}; /* -q, 3 % long */
    assert_int_equal(qf_guard_admit(&g, &in, &out), QF_OK);
    assert_float_equal(out.q.w, q.w, 1e-6);
    assert_float_equal(out.q.z, q.z, 1e-6);
}

static void test_jump_and_gap_reset(void **state)
{
    qf_guard g;
    qf_guard_init(&g, NULL);
    qf_sample in = tu_sample(0, QF_QUAT_IDENTITY), out;
    qf_guard_admit(&g, &in, &out);
    in.t_ns = 10;
    in.q = tu_axis_angle(0, 1, 0, 1.5); /* 86 degrees: fine */
    assert_int_equal(qf_guard_admit(&g, &in, &out), QF_OK);
    in.t_ns = 20;
    in.q = tu_axis_angle(0, 1, 0, 1.5 + 1.65); /* +94.5 degrees */
    assert_int_equal(qf_guard_admit(&g, &in, &out), QF_RESET_JUMP);
    in.t_ns = 20 + 250000001;
    assert_int_equal(qf_guard_admit(&g, &in, &out), QF_RESET_GAP);
    /* extreme timestamps do not overflow the gap check */
    in.t_ns = INT64_MAX;
    assert_int_equal(qf_guard_admit(&g, &in, &out), QF_RESET_GAP);
}

static void test_bad_settings(void **state)
{
    qf_guard g;
    qf_guard_settings s = qf_guard_defaults;
    s.unit_tolerance = 0.0f;
    assert_int_equal(qf_guard_init(&g, &s), QF_ERR_PARAM);
    s = qf_guard_defaults;
    s.max_jump_rad = NAN;
    assert_int_equal(qf_guard_init(&g, &s), QF_ERR_PARAM);
    assert_int_equal(qf_guard_init(NULL, NULL), QF_ERR_NULL);
    assert_int_equal(qf_guard_check_settings(NULL), QF_ERR_NULL);
    assert_int_equal(qf_guard_check_settings(&s), QF_ERR_PARAM);
    assert_int_equal(qf_guard_check_settings(&qf_guard_defaults), QF_OK);
    qf_sample in = tu_sample(0, QF_QUAT_IDENTITY);
    assert_int_equal(qf_guard_admit(&g, &in, NULL), QF_ERR_NULL);
}

static void test_status_strings(void **state)
{
    assert_string_equal(qf_status_str(QF_OK), "ok");
    assert_string_equal(qf_status_str(QF_REJECT_TIME), "reject_time");
    assert_string_equal(qf_status_str((qf_status)99), "unknown");
    assert_true(qf_status_is_reject(QF_REJECT_LOST));
    assert_false(qf_status_is_reject(QF_RESET_GAP));
    assert_true(qf_status_is_reset(QF_RESET_GAP));
    assert_true(qf_status_is_error(QF_ERR_PARAM));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_first_sample_starts), cmocka_unit_test(test_rejections_leave_state),
        cmocka_unit_test(test_normalise_and_sign),  cmocka_unit_test(test_jump_and_gap_reset),
        cmocka_unit_test(test_bad_settings),        cmocka_unit_test(test_status_strings),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
