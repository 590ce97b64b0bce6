/* SPDX-License-Identifier: MIT */
/* The fixed-point filters (qf_fx_chain and the families) against the float
 * build, the guard rules in fixed point, and the extremes: near-pi
 * rotations per sample, 180-degree flips, the largest kernels and
 * prediction horizons, positions at the edge of Q11.20 (run under UBSan by
 * make test-asan: no overflow anywhere). */
#include <string.h>

#include "fx_testutil.h"

/* the wobble at a speed (rad/s) with noise (rad) */
typedef struct wobble_args {
    double speed, noise;
} wobble_args;

static qf_sample wobble(int i, uint64_t *st, const void *arg)
{
    const wobble_args *w = arg;
    return tu_wobble(i, st, w->speed, w->noise, 0, 0);
}

/* Run text through both builds: statuses identical, the largest angle and
 * position difference within bounds. */
static void compare_with_float(const char *text, double speed, double noise, double max_angle,
                               double max_pos)
{
    const wobble_args w = {speed, noise};
    const tu_fx_diff d = tu_fx_vs_float(text, 1500, wobble, &w);
    assert_true(d.angle <= max_angle);
    assert_true(d.position <= max_pos);
}

/* The float build itself rounds to float32 (~1e-7 rad per operation); the
 * fixed-point build keeps 2^-30: their difference is the float error. */
static void test_families_match_float(void **state)
{
    (void)state;
    compare_with_float("none", 1.0, 0.01, 1e-6, 2e-6);
    compare_with_float("spfir", 1.0, 0.01, 2e-6, 4e-6);
    compare_with_float("spfir kernel=1,4,6,4,1 predict=2 trace=5", 2.0, 0.01, 4e-6, 4e-6);
    compare_with_float("spfir asymmetric=4 predict=1", 2.0, 0.01, 4e-6, 4e-6);
    /* sum |b| = 6 > 5: the mask sum in exact int64 instead of int32 split products */
    compare_with_float("spfir kernel=1,1,1,1,1,1,1,1,1,1,1,1,1 future=0", 1.0, 0.01, 2e-6, 4e-6);
    compare_with_float("epfir kernel=1,6,15,20,15 future=1", 1.0, 0.01, 2e-6, 4e-6);
    compare_with_float("des alpha=0.3 tau=1", 1.0, 0.01, 2e-6, 1e-5);
    compare_with_float("des alpha=0.5 tau=1.5 interp=slerp", 1.0, 0.01, 2e-6, 1e-5);
    compare_with_float("des alpha=0.5 tau=1.5 interp=lerp", 1.0, 0.01, 2e-6, 1e-5);
    compare_with_float("kalman model=cv process=0.001 measure=0.1", 1.0, 0.01, 4e-6, 1e-5);
    compare_with_float("kalman model=ca process=0.0001 measure=0.01 tau=1.5", 1.0, 0.01, 4e-6,
                       1e-5);
    compare_with_float("none predict=2 trace=4 trace_weights=uniform", 1.0, 0.01, 4e-6, 4e-6);
}

/* Near-pi rotations every sample (max_jump = pi admits them), the largest
 * kernel, the longest trace and the largest horizon at once. */
static void test_extremes_large_rotations(void **state)
{
    (void)state;
    const char *texts[] = {
        "spfir binomial=32 max_jump=3.14159 predict=64 trace=64",
        "spfir binomial=32 future=0 max_jump=3.14159 predict=64 trace=64 trace_weights=uniform",
        "epfir binomial=32 max_jump=3.14159 predict=64 trace=64",
        "des alpha=0.9999 tau=64 max_jump=3.14159 predict=64 trace=64",
        "des alpha=0.9999 tau=63.5 interp=slerp max_jump=3.14159",
        "des alpha=0.9999 tau=63.5 interp=lerp max_jump=3.14159",
        "kalman model=ca process=1e12 measure=1e-12 tau=64 max_jump=3.14159 predict=64 trace=64",
        "kalman model=cv process=1e-12 measure=1e12 tau=64 max_jump=3.14159",
    };
    static qf_chain fl;
    static qf_fx_chain fx;
    for (unsigned k = 0; k < sizeof texts / sizeof texts[0]; k++) {
        qf_config c = tu_config(texts[k]);
        assert_int_equal(qf_chain_init(&fl, &c), QF_OK);
        assert_int_equal(qf_fx_chain_init(&fx, &c), QF_OK);
        uint64_t st = 9;
        double worst = 0;
        for (int i = 0; i < 400; i++) {
            /* steps of 179.9 degrees about a wandering axis, and exact
             * 180-degree flips, with the sign of q chosen at random */
            double a = i % 5 == 0 ? 3.14159265358979 : 3.1398;
            qf_quat step = tu_axis_angle(1.0, tu_rand(&st), 0.3, a);
            static qf_quat q = {1, 0, 0, 0};
            qf_quat r = tu_mul(q, step);
            double n = tu_quat_norm(r);
            q = (qf_quat){(float)(r.w / n), (float)(r.x / n), (float)(r.y / n), (float)(r.z / n)};
            qf_sample s = tu_sample(1000 + (int64_t)i * 8333333, q);
            if (tu_rand(&st) < 0.5) s.q = (qf_quat){-q.w, -q.x, -q.y, -q.z};
            s.flags = QF_SAMPLE_POSITION;
            s.p = (qf_vec3){(float)(2047.0 * ((i & 1) ? 1 : -1)), 2047.9f, -2047.9f};
            qf_pose pa, pb;
            qf_status sa = qf_chain_step(&fl, &s, &pa);
            qf_status sb = qf_fx_chain_step_float(&fx, &s, &pb);
            assert_int_equal(sa, sb);
            assert_pose_finite(&pb);
            assert_true(fabs(tu_quat_norm(pb.q) - 1.0) < 1e-6);
            /* positions saturate inside Q11.20, never wrap in sign */
            assert_true(fabsf(pb.p.x) <= 2048.0f && fabsf(pb.p.y) <= 2048.0f);
            assert_true(pb.p.y > 0.0f && pb.p.z < 0.0f);
            worst = fmax(worst, tu_angle(pa.q, pb.q));
        }
        print_message("%-88s vs float %.2e rad\n", texts[k], worst);
        /* the float build's own rounding (float32) is amplified by the
         * horizon (x64) and, for des, by the trend gain 1 + 64 alpha/(1 -
         * alpha) = 6.4e5: there the float build is the less exact one */
        assert_true(worst <= (texts[k][0] == 'd' ? 2e-3 : 1e-5));
    }
}

static void test_guard_rules_in_fixed_point(void **state)
{
    (void)state;
    static qf_fx_chain fx;
    qf_config c = tu_config("spfir");
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_OK);
    qf_pose out;
    qf_sample s = tu_sample(100, (qf_quat){NAN, 0, 0, 0});
    assert_int_equal(qf_fx_chain_step_float(&fx, &s, &out), QF_REJECT_NONFINITE);
    assert_true(out.q.w == 1.0f && out.q.x == 0.0f); /* identity before the first sample */
    s.q = (qf_quat){0, 0, 0, 0};
    assert_int_equal(qf_fx_chain_step_float(&fx, &s, &out), QF_REJECT_ZERO);
    s.q = (qf_quat){1.2f, 0, 0, 0};
    assert_int_equal(qf_fx_chain_step_float(&fx, &s, &out), QF_REJECT_NONUNIT);
    s.q = (qf_quat){0.8f, 0, 0, 0};
    assert_int_equal(qf_fx_chain_step_float(&fx, &s, &out), QF_REJECT_NONUNIT);
    s.q = (qf_quat){3.0f, 0, 0, 0}; /* beyond Q1.30 */
    assert_int_equal(qf_fx_chain_step_float(&fx, &s, &out), QF_REJECT_NONUNIT);
    s.q = (qf_quat){1.2f, 0, 0, 0}; /* the norm is tested before the position */
    s.flags = QF_SAMPLE_POSITION;
    s.p.x = NAN;
    assert_int_equal(qf_fx_chain_step_float(&fx, &s, &out), QF_REJECT_NONUNIT);
    s.q = (qf_quat){1.0f, 0, 0, 0};
    assert_int_equal(qf_fx_chain_step_float(&fx, &s, &out), QF_REJECT_NONFINITE);
    s.flags = QF_SAMPLE_LOST;
    assert_int_equal(qf_fx_chain_step_float(&fx, &s, &out), QF_REJECT_LOST);
    s.flags = 0;
    s.q = tu_axis_angle(0, 0, 1, 0.5);
    assert_int_equal(qf_fx_chain_step_float(&fx, &s, &out), QF_WARMUP);
    qf_pose first = out;
    assert_int_equal(qf_fx_chain_step_float(&fx, &s, &out), QF_REJECT_TIME);
    assert_memory_equal(&out, &first, sizeof out); /* repeated exactly */
    s.t_ns = 50;
    assert_int_equal(qf_fx_chain_step_float(&fx, &s, &out), QF_REJECT_TIME);
    s.t_ns = 200;
    s.q = tu_axis_angle(0, 0, 1, 0.5 + 2.2); /* 126 degrees > 90: reset */
    assert_int_equal(qf_fx_chain_step_float(&fx, &s, &out), QF_RESET_JUMP);
    assert_true(tu_angle(out.q, s.q) < 1e-6);
    s.t_ns = 200 + 300000000; /* 300 ms > 250 ms */
    assert_int_equal(qf_fx_chain_step_float(&fx, &s, &out), QF_RESET_GAP);
    s.t_ns += 1000;
    s.q = (qf_quat){-s.q.w, -s.q.x, -s.q.y, -s.q.z}; /* antipodal: silent */
    assert_int_equal(qf_fx_chain_step_float(&fx, &s, &out), QF_WARMUP);
    /* the integer API directly: every int32 quaternion gets a status */
    qf_fx_sample fs = {1000000000, {INT32_MIN, INT32_MIN, INT32_MIN, INT32_MIN}, {0, 0, 0}, 0};
    qf_fx_pose fo;
    assert_int_equal(qf_fx_chain_step(&fx, &fs, &fo), QF_REJECT_NONUNIT);
    fs.q = (qf_fx_quat){0, 0, 0, 1};
    assert_int_equal(qf_fx_chain_step(&fx, &fs, &fo), QF_REJECT_ZERO);
    /* reset reproduces a fresh chain */
    qf_fx_chain_reset(&fx);
    s.flags = 0;
    s.t_ns = 5;
    s.q = tu_axis_angle(0, 0, 1, 0.5);
    assert_int_equal(qf_fx_chain_step_float(&fx, &s, &out), QF_WARMUP);
    assert_memory_equal(&out, &first, sizeof out);
    /* null pointers */
    assert_int_equal(qf_fx_chain_step(NULL, &fs, &fo), QF_ERR_NULL);
    assert_int_equal(qf_fx_chain_step_float(&fx, NULL, &out), QF_ERR_NULL);
}

static void test_settings_outside_fixed_point(void **state)
{
    (void)state;
    static qf_fx_chain fx;
    qf_config c = tu_config("adaptive"); /* form=direct: no fixed-point build */
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_ERR_PARAM);
    c = tu_config("spfir kernel=-3,1,5"); /* a = (-3,1,5)/3: tap 5/3 ok, sum |a| = 3 ok */
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_OK);
    c = tu_config("spfir kernel=-3,1,6"); /* tap 6/4 ok, but sum |a| = 2.5 ok */
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_OK);
    c = tu_config("spfir kernel=-5,1,6"); /* tap 6/2 = 3 > 2: no Q1.30 form */
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_ERR_PARAM);
    c = tu_config("epfir kernel=-5,1,6");
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_ERR_PARAM);
    c = tu_config("spfir kernel=-1,-1,-1,1.5,1.5,1.5"); /* sum |a| = 7.5/1.5 = 5 > 3.99 */
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_ERR_PARAM);
    assert_int_equal(qf_fx_chain_init(NULL, &c), QF_ERR_NULL);
    assert_true(qf_fx_chain_sizeof() == sizeof(qf_fx_chain));
}

/* The families' own API (what qf_fx_chain dispatches to). */
static void test_family_api(void **state)
{
    (void)state;
    qf_fx_spfir sp;
    qf_fx_spfir_settings s = qf_fx_spfir_defaults;
    assert_int_equal(qf_fx_spfir_set(&s, "binomial", "6"), QF_OK);
    assert_int_equal(qf_fx_spfir_set(&s, "nonsense", "1"), QF_ERR_PARAM);
    assert_int_equal(qf_fx_spfir_init(&sp, &s), QF_OK);
    assert_int_equal(sp.fir.n, 7);
    assert_int_equal(sp.a[3], (int32_t)lrint(20.0 / 64.0 * 1073741824.0));
    qf_fx_des d;
    assert_int_equal(qf_fx_des_init(&d, NULL), QF_OK);
    qf_fx_des_settings ds = qf_fx_des_defaults;
    assert_int_equal(qf_fx_des_set(&ds, "alpha", "1.5"), QF_ERR_PARAM);
    ds.alpha = 1.0f;
    assert_int_equal(qf_fx_des_init(&d, &ds), QF_ERR_PARAM);
    qf_fx_kalman k;
    assert_int_equal(qf_fx_kalman_init(&k, NULL), QF_OK);
    qf_fx_kalman_settings ks = qf_fx_kalman_defaults;
    assert_int_equal(qf_fx_kalman_set(&ks, "process", "1e13"), QF_ERR_PARAM);
    qf_fx_epfir e;
    assert_int_equal(qf_fx_epfir_init(&e, NULL), QF_OK);
    qf_fx_none n;
    assert_int_equal(qf_fx_none_init(&n, NULL), QF_OK);
    qf_fx_none_settings ns = qf_fx_none_defaults;
    assert_int_equal(qf_fx_none_set(&ns, "x", "1"), QF_ERR_PARAM);
    qf_fx_predict p;
    qf_predict_settings ps = qf_predict_defaults;
    ps.trace = 0;
    assert_int_equal(qf_fx_predict_init(&p, &ps), QF_ERR_PARAM);
    ps.trace = 64;
    ps.tau = 65.0f;
    assert_int_equal(qf_fx_predict_init(&p, &ps), QF_ERR_PARAM);

    /* kalman: the covariance stops once it reached its float fixed point,
     * and the gains then equal the float filter's steady state */
    qf_fx_sample fs = {1, {1 << 30, 0, 0, 0}, {0, 0, 0}, 0};
    qf_fx_pose o;
    for (int i = 0; i < 2000; i++) {
        fs.t_ns = 1 + (int64_t)i * 1000000;
        qf_fx_kalman_step(&k, &fs, &o);
    }
    assert_int_equal(k.converged, 1);
    /* Q/R = 1e-2: steady-state cv gains (0.369, 0.079), qfilter/kalman.h */
    assert_true(k.converged);
    assert_true(fabs(k.k[0] / 1073741824.0 - 0.369) < 0.001);
    assert_true(fabs(k.k[1] / 1073741824.0 - 0.079) < 0.001);
}

/* ca: the float recursion ends in a 2-cycle of last-bit flips; the gains
 * freeze there and stay within a float ulp of the float filter's */
static void test_kalman_ca_covariance_freezes(void **state)
{
    (void)state;
    qf_fx_kalman k;
    qf_kalman fl;
    qf_fx_kalman_settings s = qf_fx_kalman_defaults;
    s.model = QF_KALMAN_CA;
    assert_int_equal(qf_fx_kalman_init(&k, &s), QF_OK);
    assert_int_equal(qf_kalman_init(&fl, &s), QF_OK);
    qf_fx_sample fs = {1, {1 << 30, 0, 0, 0}, {0, 0, 0}, 0};
    qf_sample in = tu_sample(1, (qf_quat){1, 0, 0, 0});
    qf_fx_pose o;
    qf_pose fo;
    for (int i = 0; i < 1000; i++) {
        fs.t_ns = in.t_ns = 1 + (int64_t)i * 1000000;
        qf_fx_kalman_step(&k, &fs, &o);
        qf_kalman_step(&fl, &in, &fo);
    }
    assert_int_equal(k.converged, 1);
    for (int i = 0; i < 6; i++)
        assert_true(fabsf(k.P[i] - fl.P[i]) <= 1e-6f * fabsf(fl.P[i]));
}

/* Every family through the chain: a rejection before the first sample
 * repeats the identity (the guard tests the norm before a non-finite
 * position), reset restarts exactly, the batch call equals single steps. */
static void test_chain_every_family(void **state)
{
    (void)state;
    const char *texts[] = {"none",
                           "spfir",
                           "epfir",
                           "des",
                           "kalman",
                           "spfir predict=1",
                           "kalman model=ca predict=2",
                           "oneeuro predict=2"};
    static qf_fx_chain fx;
    for (unsigned k = 0; k < sizeof texts / sizeof texts[0]; k++) {
        qf_config c = tu_config(texts[k]);
        assert_int_equal(qf_fx_chain_init(&fx, &c), QF_OK);
        qf_pose out;
        qf_sample bad = tu_sample(10, (qf_quat){0.5f, 0, 0, 0});
        bad.flags = QF_SAMPLE_POSITION;
        bad.p.y = INFINITY; /* |q| = 0.5 fails first: nonunit */
        assert_int_equal(qf_fx_chain_step_float(&fx, &bad, &out), QF_REJECT_NONUNIT);
        assert_true(out.q.w == 1.0f && out.q.x == 0.0f && out.p.y == 0.0f);
        bad.q = (qf_quat){1, 0, 0, 0}; /* now the position is the reason */
        assert_int_equal(qf_fx_chain_step_float(&fx, &bad, &out), QF_REJECT_NONFINITE);
        uint64_t st = 3;
        qf_sample in[40];
        qf_pose one[40], batch[40];
        int32_t status[40];
        qf_status single[40];
        for (int i = 0; i < 40; i++)
            in[i] = tu_wobble(i, &st, 1.0, 0.01, 0, 0);
        for (int i = 0; i < 40; i++)
            single[i] = qf_fx_chain_step_float(&fx, &in[i], &one[i]);
        qf_fx_chain_reset(&fx);
        assert_int_equal(qf_fx_chain_run_float(&fx, in, 40, batch, status), QF_OK);
        for (int i = 0; i < 40; i++) {
            assert_int_equal(status[i], single[i]);
            assert_memory_equal(&batch[i], &one[i], sizeof batch[i]);
        }
        qf_fx_pose last;
        assert_int_equal(qf_fx_chain_last(&fx, &last), QF_OK);
        qf_pose lf;
        qf_fx_pose_to_float(&last, &lf);
        assert_memory_equal(&lf, &batch[39], sizeof lf);
    }
    assert_int_equal(qf_fx_chain_run_float(&fx, NULL, 1, NULL, NULL), QF_ERR_NULL);
    assert_int_equal(qf_fx_chain_last(NULL, NULL), QF_ERR_NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_families_match_float),
        cmocka_unit_test(test_extremes_large_rotations),
        cmocka_unit_test(test_guard_rules_in_fixed_point),
        cmocka_unit_test(test_settings_outside_fixed_point),
        cmocka_unit_test(test_family_api),
        cmocka_unit_test(test_kalman_ca_covariance_freezes),
        cmocka_unit_test(test_chain_every_family),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
