/* SPDX-License-Identifier: MIT */
#include <stdio.h>
#include <string.h>

#include "testutil.h"

#define MS 1000000LL

static qf_chain make_chain(const char *text)
{
    qf_config c;
    assert_int_equal(qf_config_defaults(&c, QF_FILTER_NONE), QF_OK);
    assert_int_equal(qf_config_parse(&c, text, NULL), QF_OK);
    qf_chain ch;
    assert_int_equal(qf_chain_init(&ch, &c), QF_OK);
    return ch;
}

/* constant angular velocity about a fixed axis, 0.03 rad a sample */
static qf_quat rotation_at(double i) { return tu_axis_angle(0.3, -1, 0.5, 0.03 * i); }

static void test_weights(void **state)
{
    qf_predict p;
    qf_predict_settings s = qf_predict_defaults;
    s.trace = 5;
    assert_int_equal(qf_predict_init(&p, &s), QF_OK);
    const double binomial[] = {1 / 16.0, 4 / 16.0, 6 / 16.0, 4 / 16.0, 1 / 16.0};
    for (int k = 0; k < 5; k++)
        assert_float_equal(p.w[k], binomial[k], 1e-7);
    s.weights = QF_TRACE_UNIFORM;
    s.trace = 4;
    assert_int_equal(qf_predict_init(&p, &s), QF_OK);
    for (int k = 0; k < 4; k++)
        assert_float_equal(p.w[k], 0.25, 1e-7);
    s.trace = 1;
    assert_int_equal(qf_predict_init(&p, &s), QF_OK);
    assert_float_equal(p.w[0], 1.0, 0.0);
}

static void test_bad_settings(void **state)
{
    qf_predict p;
    qf_predict_settings s = qf_predict_defaults;
    s.tau = -0.5f;
    assert_int_equal(qf_predict_init(&p, &s), QF_ERR_PARAM);
    s.tau = NAN;
    assert_int_equal(qf_predict_init(&p, &s), QF_ERR_PARAM);
    s.tau = 65.0f;
    assert_int_equal(qf_predict_init(&p, &s), QF_ERR_PARAM);
    s = qf_predict_defaults;
    s.trace = 0;
    assert_int_equal(qf_predict_init(&p, &s), QF_ERR_PARAM);
    s.trace = QF_MAX_TRACE + 1;
    assert_int_equal(qf_predict_init(&p, &s), QF_ERR_PARAM);
    s = qf_predict_defaults;
    s.weights = (qf_trace_weights)7;
    assert_int_equal(qf_predict_init(&p, &s), QF_ERR_PARAM);
    assert_int_equal(qf_predict_init(NULL, NULL), QF_ERR_NULL);
    assert_int_equal(qf_predict_init(&p, NULL), QF_OK);
    qf_pose out;
    assert_int_equal(qf_predict_peek(&p, -1.0f, &out), QF_ERR_PARAM);
    assert_int_equal(qf_predict_peek(&p, 1.0f, NULL), QF_ERR_NULL);
    qf_config c;
    qf_config_defaults(&c, QF_FILTER_SPFIR);
    assert_int_equal(qf_config_parse(&c, "spfir predict=1 trace_weights=gauss", NULL),
                     QF_ERR_PARAM);
    assert_int_equal(qf_config_parse(&c, "spfir predict=-1", NULL), QF_OK);
    qf_chain ch;
    assert_int_equal(qf_chain_init(&ch, &c), QF_ERR_PARAM);
    /* peek needs the predictor */
    ch = make_chain("spfir");
    assert_int_equal(qf_chain_peek(&ch, 1.0f, &out), QF_ERR_PARAM);
}

static void test_compensates_delay(void **state)
{
    /* spfir with delay R = 2, predictor tau = 2: under constant angular
     * velocity every displacement is the same, so the extrapolation lands
     * on the newest input exactly once both histories are full */
    const char *settings[] = {"spfir predict=2 trace=5 trace_weights=binomial",
                              "spfir predict=2 trace=3 trace_weights=uniform",
                              /* a[-3..1] = (1 6 15 20 15)/57 has its centroid at
                               * -15/57: the effective delay is R + 15/57 */
                              "spfir asymmetric=4 predict=1.2631579 trace=4",
                              "epfir predict=2 trace=5"};
    const int trace[] = {5, 3, 4, 5};
    for (int k = 0; k < 4; k++) {
        qf_chain ch = make_chain(settings[k]);
        for (int i = 0; i < 40; i++) {
            qf_sample in = tu_sample((i + 1) * MS, rotation_at(i));
            qf_pose out;
            qf_status st = qf_chain_step(&ch, &in, &out);
            /* warm-up: the smoother's W = 5 samples and, counted from the
             * same start, the predictor's n displacements (n + 1 samples) */
            int warm = trace[k] + 1 > 5 ? trace[k] + 1 : 5;
            assert_int_equal(st, i + 1 < warm ? QF_WARMUP : QF_OK);
            /* exact once the trace holds only displacements between
             * smoother outputs of full windows (from sample 4 on) */
            if (i >= 4 + trace[k]) assert_true(tu_angle(out.q, in.q) < 2e-6);
        }
    }
}

static void test_warmup_and_restart(void **state)
{
    qf_predict p;
    qf_predict_settings s = {1.0f, 3, QF_TRACE_UNIFORM};
    assert_int_equal(qf_predict_init(&p, &s), QF_OK);
    qf_pose in = {rotation_at(0), {0, 0, 0}}, out;
    /* restart: output = input */
    assert_int_equal(qf_predict_step(&p, QF_OK, &in, &out), QF_WARMUP);
    assert_true(tu_angle(out.q, in.q) < 1e-7);
    /* displacements before the restart count as zero: with one displacement
     * of 0.03 rad, vbar is a third of it */
    in.q = rotation_at(1);
    assert_int_equal(qf_predict_step(&p, QF_OK, &in, &out), QF_WARMUP);
    assert_true(fabs(tu_angle(out.q, rotation_at(1 + 1.0 / 3))) < 2e-6);
    in.q = rotation_at(2);
    assert_int_equal(qf_predict_step(&p, QF_OK, &in, &out), QF_WARMUP);
    assert_true(tu_angle(out.q, rotation_at(2 + 2.0 / 3)) < 2e-6);
    in.q = rotation_at(3);
    assert_int_equal(qf_predict_step(&p, QF_OK, &in, &out), QF_OK);
    assert_true(tu_angle(out.q, rotation_at(4)) < 2e-6);
    /* upstream warm-up and resets pass through */
    in.q = rotation_at(4);
    assert_int_equal(qf_predict_step(&p, QF_WARMUP, &in, &out), QF_WARMUP);
    /* upstream rejection: previous output repeated, state kept */
    qf_pose prev = out;
    qf_predict before = p;
    assert_int_equal(qf_predict_step(&p, QF_REJECT_TIME, &in, &out), QF_REJECT_TIME);
    assert_memory_equal(&out, &prev, sizeof out);
    assert_memory_equal(&before, &p, sizeof p);
    /* upstream errors are returned untouched */
    assert_int_equal(qf_predict_step(&p, QF_ERR_PARAM, &in, &out), QF_ERR_PARAM);
    /* reset: history cleared, output = input */
    in.q = rotation_at(20);
    assert_int_equal(qf_predict_step(&p, QF_RESET_JUMP, &in, &out), QF_RESET_JUMP);
    assert_true(tu_angle(out.q, in.q) < 1e-7);
    in.q = rotation_at(21);
    assert_int_equal(qf_predict_step(&p, QF_OK, &in, &out), QF_WARMUP);
    assert_true(tu_angle(out.q, rotation_at(21 + 1.0 / 3)) < 2e-6);
}

static void test_peek_equals_step(void **state)
{
    const float taus[] = {0.0f, 0.5f, 1.0f, 2.5f, 7.0f};
    for (int k = 0; k < 5; k++) {
        char text[128];
        snprintf(text, sizeof text, "spfir kernel=1,2,3,2,1 predict=%g trace=4", taus[k]);
        qf_chain ch = make_chain(text),
                 probe = make_chain("spfir kernel=1,2,3,2,1 predict=0 trace=4");
        uint64_t rs = 99;
        for (int i = 0; i < 30; i++) {
            double wobble = 0.05 * (tu_rand(&rs) - 0.5);
            qf_sample in = tu_sample((i + 1) * MS, tu_axis_angle(1, 0.2, 0, 0.02 * i + wobble));
            in.flags = QF_SAMPLE_POSITION;
            in.p = (qf_vec3){0.01f * i, (float)wobble, 1.0f};
            qf_pose out, peeked;
            qf_chain_step(&ch, &in, &out);
            qf_chain_step(&probe, &in, &peeked);
            assert_int_equal(qf_chain_peek(&probe, taus[k], &peeked), QF_OK);
            assert_true(tu_angle(out.q, peeked.q) < 1e-6);
            assert_float_equal(out.p.x, peeked.p.x, 1e-6);
            assert_float_equal(out.p.y, peeked.p.y, 1e-6);
        }
        /* peek changes nothing */
        qf_chain before = ch;
        qf_pose o;
        qf_chain_peek(&ch, 3.0f, &o);
        assert_memory_equal(&before, &ch, sizeof ch);
    }
}

static void test_positions(void **state)
{
    /* linear motion: predict=2 after a symmetric R = 2 kernel gives back
     * the newest position once warm */
    qf_chain ch = make_chain("spfir predict=2 trace=3 trace_weights=uniform");
    for (int i = 0; i < 20; i++) {
        qf_sample in = tu_sample((i + 1) * MS, QF_QUAT_IDENTITY);
        in.flags = QF_SAMPLE_POSITION;
        in.p = (qf_vec3){0.1f * i, -0.05f * i, 2.0f};
        qf_pose out;
        qf_chain_step(&ch, &in, &out);
        if (i >= 8) {
            assert_float_equal(out.p.x, 0.1 * i, 1e-5);
            assert_float_equal(out.p.y, -0.05 * i, 1e-5);
            assert_float_equal(out.p.z, 2.0, 1e-6);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_weights),           cmocka_unit_test(test_bad_settings),
        cmocka_unit_test(test_compensates_delay), cmocka_unit_test(test_warmup_and_restart),
        cmocka_unit_test(test_peek_equals_step),  cmocka_unit_test(test_positions),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
