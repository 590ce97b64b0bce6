/* SPDX-License-Identifier: MIT */
/* qf_chain_run (src/chain_batch.c) against qf_chain_step, sample by sample:
 * every family, with and without the predictor, with bad samples in the
 * input, gives bit-identical outputs and the same statuses; null arguments
 * and an empty run. */
#include <math.h>
#include <string.h>

#include "testutil.h"

#define N_SAMPLES 300

static void init_chain(qf_chain *ch, qf_family f, int predict)
{
    qf_config c;
    assert_int_equal(qf_config_defaults(&c, f), QF_OK);
    if (predict) assert_int_equal(qf_config_parse(&c, "predict=1.5 trace=4", NULL), QF_OK);
    assert_int_equal(qf_chain_init(ch, &c), QF_OK);
}

static void fill(qf_sample *s)
{
    for (int i = 0; i < N_SAMPLES; i++) {
        double t = i * 0.01;
        s[i] = tu_sample((int64_t)i * 10000000,
                         tu_axis_angle(sin(0.7 * t), 1.0, 0.3 * cos(1.3 * t),
                                       0.8 * sin(2.0 * t) + 0.002 * sin(97.0 * i)));
        s[i].p.x = (float)(0.1 * sin(t));
        s[i].flags = QF_SAMPLE_POSITION;
    }
    s[40].q.w = NAN;               /* reject_nonfinite */
    s[41].t_ns = s[40].t_ns;       /* reject_time */
    s[90].flags |= QF_SAMPLE_LOST; /* reject_lost */
    for (int i = 200; i < N_SAMPLES; i++)
        s[i].t_ns += 400000000; /* a gap: reset_gap at 200 */
}

static void test_run_equals_steps(void **state)
{
    static qf_sample in[N_SAMPLES];
    static qf_pose a[N_SAMPLES], b[N_SAMPLES];
    static qf_status sa[N_SAMPLES], sb[N_SAMPLES];
    static qf_chain one, batch;
    fill(in);
    int seen_reject = 0, seen_gap = 0;
    for (int predict = 0; predict <= 1; predict++) {
        for (int f = 0; f < QF_FILTER_COUNT; f++) {
            init_chain(&one, (qf_family)f, predict);
            init_chain(&batch, (qf_family)f, predict);
            for (int i = 0; i < N_SAMPLES; i++)
                sa[i] = qf_chain_step(&one, &in[i], &a[i]);
            memset(b, 0xff, sizeof b);
            assert_int_equal(qf_chain_run(&batch, in, N_SAMPLES, b, sb), QF_OK);
            for (int i = 0; i < N_SAMPLES; i++) {
                assert_int_equal(sa[i], sb[i]);
                assert_memory_equal(&a[i], &b[i], sizeof a[i]);
                seen_reject += sa[i] == QF_REJECT_LOST;
                seen_gap += sa[i] == QF_RESET_GAP;
            }
            /* the instance ends in the same state: the next step agrees too */
            qf_pose na, nb;
            qf_sample next = in[N_SAMPLES - 1];
            next.t_ns += 10000000;
            assert_int_equal(qf_chain_step(&one, &next, &na), qf_chain_step(&batch, &next, &nb));
            assert_memory_equal(&na, &nb, sizeof na);
        }
    }
    assert_int_equal(seen_reject, 2 * QF_FILTER_COUNT);
    assert_int_equal(seen_gap, 2 * QF_FILTER_COUNT);
}

static void test_run_arguments(void **state)
{
    static qf_chain ch;
    qf_sample in[1];
    qf_pose out[1];
    qf_status st[1];
    in[0] = tu_sample(0, tu_axis_angle(1, 0, 0, 0.1));
    init_chain(&ch, QF_FILTER_NONE, 0);
    assert_int_equal(qf_chain_run(NULL, in, 1, out, st), QF_ERR_NULL);
    assert_int_equal(qf_chain_run(&ch, NULL, 1, out, st), QF_ERR_NULL);
    assert_int_equal(qf_chain_run(&ch, in, 1, NULL, st), QF_ERR_NULL);
    assert_int_equal(qf_chain_run(&ch, in, 1, out, NULL), QF_ERR_NULL);
    assert_int_equal(qf_chain_run(&ch, NULL, 0, NULL, NULL), QF_OK);
    assert_int_equal(qf_chain_run(&ch, in, 1, out, st), QF_OK);
    assert_int_equal(st[0], QF_OK);
    /* an instance whose family is out of range: the error comes back */
    ch.config.family = QF_FILTER_COUNT;
    st[0] = QF_OK;
    assert_int_equal(qf_chain_run(&ch, in, 1, out, st), QF_ERR_PARAM);
}

/* qf_chain_run_f64 on double rows equals qf_chain_run on the same rows
 * rounded to float: every family with the predictor, doubles that round
 * (not exactly representable), beyond float's range (an infinity: rejected
 * as non-finite) and NaN, positions given and not. */
static void test_run_f64_equals_run(void **state)
{
    static qf_sample in[N_SAMPLES];
    static double t_q[4 * N_SAMPLES], t_p[3 * N_SAMPLES], q_out[4 * N_SAMPLES],
        p_out[3 * N_SAMPLES];
    static int64_t t_ns[N_SAMPLES];
    static uint32_t flags[N_SAMPLES];
    static qf_pose ref[N_SAMPLES];
    static qf_status s_ref[N_SAMPLES], s_f64[N_SAMPLES];
    static qf_chain a, b;
    fill(in);
    for (int i = 0; i < N_SAMPLES; i++) {
        /* a double a little off the float the sample holds: the C cast's rounding */
        const double off = 1e-10 * sin(3.0 * i);
        t_ns[i] = in[i].t_ns;
        flags[i] = in[i].flags;
        t_q[4 * i] = in[i].q.w + off;
        t_q[4 * i + 1] = in[i].q.x - off;
        t_q[4 * i + 2] = in[i].q.y;
        t_q[4 * i + 3] = in[i].q.z;
        t_p[3 * i] = in[i].p.x + off;
        t_p[3 * i + 1] = in[i].p.y;
        t_p[3 * i + 2] = in[i].p.z;
    }
    t_q[4 * 60 + 2] = 1e300;  /* beyond float: +inf in the float row */
    t_p[3 * 70 + 1] = -1e300; /* -inf */
    t_q[4 * 80 + 3] = NAN;
    for (int i = 0; i < N_SAMPLES; i++) {
        in[i].q.w = (float)t_q[4 * i];
        in[i].q.x = (float)t_q[4 * i + 1];
        in[i].q.y = i == 60 ? INFINITY : (float)t_q[4 * i + 2];
        in[i].q.z = (float)t_q[4 * i + 3];
        in[i].p.x = (float)t_p[3 * i];
        in[i].p.y = i == 70 ? -INFINITY : (float)t_p[3 * i + 1];
        in[i].p.z = (float)t_p[3 * i + 2];
    }
    int rejected = 0;
    for (int f = 0; f < QF_FILTER_COUNT; f++) {
        init_chain(&a, (qf_family)f, 1);
        init_chain(&b, (qf_family)f, 1);
        assert_int_equal(qf_chain_run(&a, in, N_SAMPLES, ref, s_ref), QF_OK);
        assert_int_equal(
            qf_chain_run_f64(&b, N_SAMPLES, t_ns, t_q, t_p, flags, q_out, p_out, s_f64), QF_OK);
        for (int i = 0; i < N_SAMPLES; i++) {
            assert_int_equal(s_ref[i], s_f64[i]);
            const float qo[4] = {(float)q_out[4 * i], (float)q_out[4 * i + 1],
                                 (float)q_out[4 * i + 2], (float)q_out[4 * i + 3]};
            const float po[3] = {(float)p_out[3 * i], (float)p_out[3 * i + 1],
                                 (float)p_out[3 * i + 2]};
            assert_memory_equal(qo, &ref[i].q, sizeof qo);
            assert_memory_equal(po, &ref[i].p, sizeof po);
            rejected += (i == 60 || i == 70 || i == 80) && s_f64[i] == QF_REJECT_NONFINITE;
        }
    }
    assert_int_equal(rejected, 3 * QF_FILTER_COUNT);
    /* no positions (p NULL): the flags default to 0, as qf_sample's zero position */
    init_chain(&a, QF_FILTER_NONE, 0);
    init_chain(&b, QF_FILTER_NONE, 0);
    for (int i = 0; i < N_SAMPLES; i++) {
        in[i].p.x = in[i].p.y = in[i].p.z = 0.0f;
        in[i].flags &= ~(uint32_t)QF_SAMPLE_POSITION;
        flags[i] = in[i].flags;
    }
    assert_int_equal(qf_chain_run(&a, in, N_SAMPLES, ref, s_ref), QF_OK);
    assert_int_equal(qf_chain_run_f64(&b, N_SAMPLES, t_ns, t_q, NULL, flags, q_out, p_out, s_f64),
                     QF_OK);
    for (int i = 0; i < N_SAMPLES; i++)
        assert_int_equal(s_ref[i], s_f64[i]);
    assert_int_equal(qf_chain_run_f64(&b, 1, t_ns, t_q, t_p, flags, q_out, NULL, s_f64),
                     QF_ERR_NULL);
    assert_int_equal(qf_chain_run_f64(NULL, 0, NULL, NULL, NULL, NULL, NULL, NULL, NULL),
                     QF_ERR_NULL);
    assert_int_equal(qf_chain_run_f64(&b, 0, NULL, NULL, NULL, NULL, NULL, NULL, NULL), QF_OK);
    /* an instance whose family is out of range: the error comes back and no
     * output of the block it stopped in is written */
    b.config.family = QF_FILTER_COUNT;
    q_out[0] = 7.0;
    s_f64[0] = QF_RESET_GAP;
    assert_int_equal(qf_chain_run_f64(&b, 20, t_ns, t_q, t_p, flags, q_out, p_out, s_f64),
                     QF_ERR_PARAM);
    assert_true(q_out[0] == 7.0);
    assert_int_equal(s_f64[0], QF_RESET_GAP);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_run_equals_steps),
        cmocka_unit_test(test_run_arguments),
        cmocka_unit_test(test_run_f64_equals_run),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
