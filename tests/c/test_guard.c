/* SPDX-License-Identifier: MIT */
#include "testutil.h"
#include "qfilter/fx_guard.h"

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

/* Rule 5's candidate run, on the float guard and the fixed-point guard
 * alike: `fx` selects which one admits. */
typedef struct both_guard {
    int fx;
    qf_guard g;
    qf_fx_guard x;
} both_guard;

static qf_status admit_t(both_guard *b, int64_t t, uint32_t flags, float qw)
{
    qf_sample in = tu_sample(t, QF_QUAT_IDENTITY), out;
    in.q.w = qw;
    in.flags = flags;
    if (!b->fx) return qf_guard_admit(&b->g, &in, &out);
    qf_fx_sample fs;
    const qf_status c = qf_fx_sample_from_float(&in, &fs);
    if (c != QF_OK) return c;
    qf_fx_quat q;
    qf_fx_pos p;
    return qf_fx_guard_admit(&b->x, &fs, &q, &p);
}

static void test_timeline_restart_rule(void **state)
{
    const int64_t ms = 1000000, gap = 250 * ms;
    for (int fx = 0; fx <= 1; fx++) {
        both_guard b;
        b.fx = fx;
        assert_int_equal(qf_guard_init(&b.g, NULL), QF_OK);
        assert_int_equal(qf_fx_guard_init(&b.x, NULL), QF_OK);
        const int64_t T = 1000 * ms;
        assert_int_equal(admit_t(&b, T, 0, 1.0f), QF_WARMUP);
        /* exactly max_gap behind is reordering (never counts), beyond it counts */
        for (int k = 0; k < 10; k++)
            assert_int_equal(admit_t(&b, T - gap, 0, 1.0f), QF_REJECT_TIME);
        /* a run of 2 (steps of exactly max_gap are consistent), a repeat of
         * its newest (ignored), a sample within max_gap behind and other
         * rejections (neither counted nor interrupting), then the third:
         * restart */
        const int64_t c1 = T - 3 * gap, c2 = c1 + gap;
        assert_int_equal(admit_t(&b, c1, 0, 1.0f), QF_REJECT_TIME);
        assert_int_equal(admit_t(&b, c2, 0, 1.0f), QF_REJECT_TIME);
        assert_int_equal(admit_t(&b, c2, 0, 1.0f), QF_REJECT_TIME);    /* duplicate */
        assert_int_equal(admit_t(&b, T - 1, 0, 1.0f), QF_REJECT_TIME); /* within gap */
        assert_int_equal(admit_t(&b, T - 1, QF_SAMPLE_LOST, 1.0f), QF_REJECT_LOST);
        assert_int_equal(admit_t(&b, c2 + 1, 0, 1.5f), QF_REJECT_NONUNIT);
        assert_int_equal(admit_t(&b, c2 + 1, 0, 1.0f), QF_RESET_GAP);
        /* the restart moved the time back: c2 + 2 is now simply next */
        const int64_t t1 = c2 + 2;
        assert_int_equal(admit_t(&b, t1, 0, 1.0f), QF_OK);
        /* a step beyond max_gap between candidates starts a new run */
        assert_int_equal(admit_t(&b, t1 - 10 * gap, 0, 1.0f), QF_REJECT_TIME);
        assert_int_equal(admit_t(&b, t1 - 9 * gap + 1, 0, 1.0f), QF_REJECT_TIME); /* new run */
        assert_int_equal(admit_t(&b, t1 - 9 * gap + 2, 0, 1.0f), QF_REJECT_TIME); /* its second */
        /* an accepted sample ends the run */
        assert_int_equal(admit_t(&b, t1 + 1, 0, 1.0f), QF_OK);
        assert_int_equal(admit_t(&b, t1 - 9 * gap + 3, 0, 1.0f), QF_REJECT_TIME);
        assert_int_equal(admit_t(&b, t1 - 9 * gap + 4, 0, 1.0f), QF_REJECT_TIME);
        /* an earlier candidate starts a new run */
        assert_int_equal(admit_t(&b, t1 - 9 * gap + 2, 0, 1.0f), QF_REJECT_TIME);
        assert_int_equal(admit_t(&b, t1 - 9 * gap + 3, 0, 1.0f), QF_REJECT_TIME);
        assert_int_equal(admit_t(&b, t1 - 9 * gap + 5, 0, 1.0f), QF_RESET_GAP);
        /* after qf_*_guard_reset the first sample starts, and the rule
         * applies to it like to any accepted sample */
        if (fx)
            qf_fx_guard_reset(&b.x);
        else
            qf_guard_reset(&b.g);
        assert_int_equal(admit_t(&b, INT64_MAX, 0, 1.0f), QF_WARMUP);
        assert_int_equal(admit_t(&b, 2, 0, 1.0f), QF_REJECT_TIME);
        assert_int_equal(admit_t(&b, 3, 0, 1.0f), QF_REJECT_TIME);
        assert_int_equal(admit_t(&b, 4, 0, 1.0f), QF_RESET_GAP);
        /* the whole int64 range: from INT64_MAX back to INT64_MIN */
        assert_int_equal(admit_t(&b, INT64_MAX, 0, 1.0f), QF_RESET_GAP);
        assert_int_equal(admit_t(&b, INT64_MAX - 1, 0, 1.0f), QF_REJECT_TIME); /* reordering */
        assert_int_equal(admit_t(&b, INT64_MIN, 0, 1.0f), QF_REJECT_TIME);
        assert_int_equal(admit_t(&b, INT64_MIN + 1, 0, 1.0f), QF_REJECT_TIME);
        assert_int_equal(admit_t(&b, INT64_MIN + 2, 0, 1.0f), QF_RESET_GAP);
        assert_int_equal(admit_t(&b, INT64_MIN + 3, 0, 1.0f), QF_OK);
    }
}

/* Position range (rule 2): the bound itself is accepted, the next float
 * beyond it is rejected, in every component and both signs. */
static void test_position_range(void **state)
{
    const float ok = QF_POSITION_MAX, over = nextafterf(QF_POSITION_MAX, INFINITY);
    for (int c = 0; c < 3; c++) {
        for (int sign = -1; sign <= 1; sign += 2) {
            qf_guard g;
            qf_guard_init(&g, NULL);
            qf_sample in = tu_sample(1, QF_QUAT_IDENTITY), out;
            in.flags = QF_SAMPLE_POSITION;
            float *pc = c == 0 ? &in.p.x : c == 1 ? &in.p.y : &in.p.z;
            *pc = (float)sign * over;
            assert_int_equal(qf_guard_admit(&g, &in, &out), QF_REJECT_NONFINITE);
            *pc = (float)sign * ok;
            assert_int_equal(qf_guard_admit(&g, &in, &out), QF_WARMUP);
            assert_true(out.p.x == in.p.x && out.p.y == in.p.y && out.p.z == in.p.z);
            /* without the position flag the values are not looked at */
            in.t_ns = 2;
            in.flags = 0;
            *pc = NAN;
            assert_int_equal(qf_guard_admit(&g, &in, &out), QF_OK);
        }
    }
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
        cmocka_unit_test(test_first_sample_starts),   cmocka_unit_test(test_rejections_leave_state),
        cmocka_unit_test(test_normalise_and_sign),    cmocka_unit_test(test_jump_and_gap_reset),
        cmocka_unit_test(test_bad_settings),          cmocka_unit_test(test_status_strings),
        cmocka_unit_test(test_timeline_restart_rule), cmocka_unit_test(test_position_range),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
