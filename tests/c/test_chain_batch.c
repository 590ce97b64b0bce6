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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_run_equals_steps),
        cmocka_unit_test(test_run_arguments),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
