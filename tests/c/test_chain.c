/* SPDX-License-Identifier: MIT */
/* The registry and the rules every family shares: run each registered
 * family through the chain with bad samples injected and check that the
 * outputs stay finite and the state is not corrupted. */
#include <stdio.h>
#include <string.h>

#include "testutil.h"

#define N_SAMPLES 200

/* Smooth hand-like motion at 100 Hz with small deterministic noise. */
static qf_sample motion(int i)
{
    double t = i * 0.01;
    qf_quat q = tu_axis_angle(sin(0.7 * t), 1.0, 0.3 * cos(1.3 * t),
                              0.8 * sin(2.0 * t) + 0.002 * sin(97.0 * i));
    qf_sample s = tu_sample((int64_t)i * 10000000, q);
    s.p.x = (float)(0.1 * sin(t));
    s.p.y = (float)(0.05 * cos(t));
    s.p.z = 1.0f;
    s.flags = QF_SAMPLE_POSITION;
    return s;
}

static const char *settings_for(qf_family f, int predict)
{
    static char buf[96];
    snprintf(buf, sizeof buf, "%s%s", qf_family_name(f), predict ? " predict=1.5 trace=4" : "");
    return buf;
}

static void init_chain(qf_chain *ch, qf_family f, int predict)
{
    qf_config c;
    assert_int_equal(qf_config_defaults(&c, QF_FILTER_NONE), QF_OK);
    size_t err = 0;
    assert_int_equal(qf_config_parse(&c, settings_for(f, predict), &err), QF_OK);
    assert_int_equal(c.family, f);
    assert_int_equal(qf_chain_init(ch, &c), QF_OK);
}

/* Each kind of bad sample, injected once, is rejected, repeats the previous
 * output, leaves the instance byte-for-byte as it was, and every later output
 * is bit-identical to a run without it (and finite). This includes the
 * repeated timestamp that makes some VR runtimes' 1€ filters emit NaN for
 * ever. */
static void test_bad_samples_leave_no_trace(void **state)
{
    static qf_chain clean, dirty, before;
    for (int predict = 0; predict <= 1; predict++) {
        for (int f = 0; f < QF_FILTER_COUNT; f++) {
            for (int kind = 0; kind < 9; kind++) {
                init_chain(&clean, (qf_family)f, predict);
                init_chain(&dirty, (qf_family)f, predict);
                for (int i = 0; i < N_SAMPLES; i++) {
                    qf_sample s = motion(i);
                    qf_pose a, b;
                    qf_status sa = qf_chain_step(&clean, &s, &a);
                    qf_status sb = qf_chain_step(&dirty, &s, &b);
                    assert_int_equal(sa, sb);
                    assert_memory_equal(&a, &b, sizeof a);
                    assert_pose_finite(&a);
                    if (i != 50) continue;
                    qf_sample bad = s; /* kind 0: the sample repeated */
                    qf_status expect = QF_REJECT_TIME;
                    switch (kind) {
                    case 0:
                        break;
                    case 1:
                        bad.t_ns -= 5000000;
                        break;
                    case 2:
                        bad.t_ns += 1;
                        bad.q.y = NAN;
                        expect = QF_REJECT_NONFINITE;
                        break;
                    case 3:
                        bad.t_ns += 1;
                        bad.q.w = INFINITY;
                        expect = QF_REJECT_NONFINITE;
                        break;
                    case 4:
                        bad.t_ns += 1;
                        bad.q = (qf_quat){0, 0, 0, 0};
                        expect = QF_REJECT_ZERO;
                        break;
                    case 5:
                        bad.t_ns += 1;
                        bad.q.w *= 3.0f;
                        expect = QF_REJECT_NONUNIT;
                        break;
                    case 6:
                        bad.t_ns += 1;
                        bad.flags |= QF_SAMPLE_LOST;
                        expect = QF_REJECT_LOST;
                        break;
                    case 7:
                        bad.t_ns += 1;
                        bad.p.z = -INFINITY;
                        expect = QF_REJECT_NONFINITE;
                        break;
                    case 8: /* the same time with new data */
                        bad.q = qf_quat_mul(tu_axis_angle(0, 1, 0, 0.1), s.q);
                        bad.p.x += 1.0f;
                        break;
                    }
                    qf_pose held;
                    before = dirty;
                    assert_int_equal(qf_chain_step(&dirty, &bad, &held), expect);
                    assert_memory_equal(&held, &b, sizeof held); /* previous output repeated */
                    assert_memory_equal(&dirty, &before, sizeof dirty);
                }
            }
        }
    }
}

/* Rejected before any sample was accepted: the output is the identity at the
 * origin, and the first good sample then starts the filter normally. */
static void test_rejected_before_first_sample(void **state)
{
    static qf_chain ch;
    for (int f = 0; f < QF_FILTER_COUNT; f++) {
        init_chain(&ch, (qf_family)f, 1);
        qf_sample bad = motion(0);
        bad.q.x = NAN;
        qf_pose out;
        assert_int_equal(qf_chain_step(&ch, &bad, &out), QF_REJECT_NONFINITE);
        assert_memory_equal(&out.q, &QF_QUAT_IDENTITY, sizeof out.q);
        assert_true(out.p.x == 0.0f && out.p.y == 0.0f && out.p.z == 0.0f);
        qf_sample good = motion(0);
        qf_status st = qf_chain_step(&ch, &good, &out);
        assert_true(st == QF_OK || st == QF_WARMUP);
        assert_true(tu_angle(out.q, good.q) < 1e-6);
    }
}

/* An antipodal representative (-q) is the same rotation: silently accepted,
 * same output up to sign. */
static void test_antipodal_input_is_silent(void **state)
{
    static qf_chain a, b;
    for (int f = 0; f < QF_FILTER_COUNT; f++) {
        init_chain(&a, (qf_family)f, 1);
        init_chain(&b, (qf_family)f, 1);
        for (int i = 0; i < N_SAMPLES; i++) {
            qf_sample s = motion(i), t = s;
            if (i % 7 == 3) t.q = (qf_quat){-s.q.w, -s.q.x, -s.q.y, -s.q.z};
            qf_pose pa, pb;
            qf_status sa = qf_chain_step(&a, &s, &pa), sb = qf_chain_step(&b, &t, &pb);
            assert_int_equal(sa, sb);
            assert_true(sa == QF_OK || sa == QF_WARMUP);
            assert_true(tu_angle(pa.q, pb.q) < 1e-5);
        }
    }
}

/* Feed `ch` and a chain started fresh on `start` the same samples i0..i1-1
 * (the motion rotated by `offset`): a restart must forget the history
 * completely, so the outputs are bit-identical. */
static void assert_behaves_fresh(qf_chain *ch, qf_family f, int predict, const qf_sample *start,
                                 qf_quat offset, int i0, int i1)
{
    static qf_chain fresh;
    init_chain(&fresh, f, predict);
    qf_pose a, b;
    qf_chain_step(&fresh, start, &b);
    for (int i = i0; i < i1; i++) {
        qf_sample s = motion(i);
        s.t_ns = start->t_ns + (int64_t)(i - i0 + 1) * 10000000;
        s.q = qf_quat_mul(offset, s.q);
        qf_status sa = qf_chain_step(ch, &s, &a);
        assert_int_equal(sa, qf_chain_step(&fresh, &s, &b));
        assert_memory_equal(&a, &b, sizeof a);
    }
}

/* The first status is warm-up (or ok for a filter without history); a jump
 * past 90 degrees or a gap past 250 ms restarts every family on the new sample
 * (output = that sample, then exactly a fresh filter's outputs), and
 * qf_chain_reset forgets the time too (an earlier timestamp is accepted). */
static void test_resets(void **state)
{
    static qf_chain ch;
    for (int predict = 0; predict <= 1; predict++) {
        for (int f = 0; f < QF_FILTER_COUNT; f++) {
            init_chain(&ch, (qf_family)f, predict);
            qf_pose out;
            for (int i = 0; i < 100; i++) {
                qf_sample s = motion(i);
                qf_status st = qf_chain_step(&ch, &s, &out);
                assert_true(st == QF_OK || st == QF_WARMUP);
            }
            const qf_quat turn = tu_axis_angle(1, 0, 0, 2.0);
            qf_sample jump = motion(100);
            jump.q = qf_quat_mul(turn, jump.q);
            assert_int_equal(qf_chain_step(&ch, &jump, &out), QF_RESET_JUMP);
            assert_true(tu_angle(out.q, jump.q) < 1e-5);
            assert_behaves_fresh(&ch, (qf_family)f, predict, &jump, turn, 101, 140);
            qf_sample gap = motion(200);
            gap.t_ns = jump.t_ns + 39 * 10000000 + 251000000;
            assert_int_equal(qf_chain_step(&ch, &gap, &out), QF_RESET_GAP);
            assert_true(tu_angle(out.q, gap.q) < 1e-5);
            assert_behaves_fresh(&ch, (qf_family)f, predict, &gap, QF_QUAT_IDENTITY, 201, 240);
            qf_chain_reset(&ch);
            qf_sample early = motion(0);
            qf_status st = qf_chain_step(&ch, &early, &out);
            assert_true(st == QF_OK || st == QF_WARMUP);
            assert_behaves_fresh(&ch, (qf_family)f, predict, &early, QF_QUAT_IDENTITY, 1, 40);
        }
    }
}

static void test_registry_and_parse_errors(void **state)
{
    qf_config c;
    qf_family fam;
    assert_int_equal(qf_family_from_name("none", &fam), QF_OK);
    assert_int_equal(fam, QF_FILTER_NONE);
    assert_int_equal(qf_family_from_name("nosuch", &fam), QF_ERR_PARAM);
    assert_null(qf_family_name(QF_FILTER_COUNT));
    assert_int_equal(qf_config_defaults(&c, QF_FILTER_COUNT), QF_ERR_PARAM);
    qf_config_defaults(&c, QF_FILTER_NONE);
    qf_config before = c;
    size_t err = 0;
    assert_int_equal(qf_config_parse(&c, "none predict=1 bogus=3", &err), QF_ERR_PARAM);
    assert_int_equal(err, 15);
    assert_memory_equal(&c, &before, sizeof c); /* unchanged on error */
    assert_int_equal(qf_config_parse(&c, "none predict=abc", &err), QF_ERR_PARAM);
    assert_int_equal(qf_config_parse(&c, "predict=1 none", &err), QF_ERR_PARAM);
    assert_int_equal(qf_config_parse(&c,
                                     "# settings file\nnone\npredict=0.5 # half a sample\n"
                                     "trace=3\ntrace_weights=uniform max_gap_ms=100\n",
                                     &err),
                     QF_OK);
    assert_int_equal(c.predict, 1);
    assert_float_equal(c.predictor.tau, 0.5f, 0);
    assert_int_equal(c.predictor.trace, 3);
    assert_int_equal(c.predictor.weights, QF_TRACE_UNIFORM);
    assert_int_equal(c.guard.max_gap_ns, 100000000);
    qf_chain ch;
    c.predictor.trace = 0;
    assert_int_equal(qf_chain_init(&ch, &c), QF_ERR_PARAM);
    c.predictor.trace = 3;
    c.guard.unit_tolerance = -1.0f;
    assert_int_equal(qf_chain_init(&ch, &c), QF_ERR_PARAM);
    assert_int_equal(qf_chain_init(NULL, &c), QF_ERR_NULL);
    assert_int_equal(qf_chain_sizeof(), sizeof(qf_chain));
}

static void test_peek_without_commit(void **state)
{
    static qf_chain ch;
    qf_config c;
    qf_config_defaults(&c, QF_FILTER_NONE);
    assert_int_equal(qf_config_parse(&c, "none predict=2 trace=3", NULL), QF_OK);
    assert_int_equal(qf_chain_init(&ch, &c), QF_OK);
    qf_pose out, peeked;
    for (int i = 0; i < 20; i++) {
        qf_sample s = motion(i);
        qf_chain_step(&ch, &s, &out);
    }
    qf_chain before = ch;
    assert_int_equal(qf_chain_peek(&ch, 2.0f, &peeked), QF_OK);
    assert_memory_equal(&peeked, &out, sizeof out);
    assert_memory_equal(&before, &ch, sizeof ch);
    assert_int_equal(qf_chain_peek(&ch, -1.0f, &peeked), QF_ERR_PARAM);
    qf_config_defaults(&c, QF_FILTER_NONE);
    qf_chain_init(&ch, &c);
    assert_int_equal(qf_chain_peek(&ch, 1.0f, &peeked), QF_ERR_PARAM);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bad_samples_leave_no_trace),
        cmocka_unit_test(test_rejected_before_first_sample),
        cmocka_unit_test(test_antipodal_input_is_silent),
        cmocka_unit_test(test_resets),
        cmocka_unit_test(test_registry_and_parse_errors),
        cmocka_unit_test(test_peek_without_commit),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
