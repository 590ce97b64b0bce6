/* SPDX-License-Identifier: MIT */
/* The fixed-point adaptive filter (qfilter/fx_adaptive.h, incremental form):
 * against the float build, against the exact answer of a constant angular
 * velocity about a fixed axis (the output is the sample `ahead` steps in the
 * future: qfilter/adaptive.h), its settings bounds, and the chain's status
 * for the direct form (no fixed-point build). The float64 reference
 * comparison on every capture and dataset is tests/py/test_fx_reference.py. */
#include <string.h>

#include "fx_testutil.h"

/* qf-tune's shape (4 knots x 15 offsets), as the profiling firmware's rows */
#define FIT                                                                                        \
    "adaptive knots=0.2,0.6,1.5,4 "                                                                \
    "weights0=0.1125,0.105,0.0975,0.09,0.0825,0.075,0.0675,0.06,0.0525,0.045,0.0375,0.03,"         \
    "0.0225,0.015,0.0075 "                                                                         \
    "weights1=0.0875,0.08167,0.07583,0.07,0.06417,0.05833,0.0525,0.04667,0.04083,0.035,"           \
    "0.02917,0.02333,0.0175,0.01167,0.005833 "                                                     \
    "weights2=0.05,0.04667,0.04333,0.04,0.03667,0.03333,0.03,0.02667,0.02333,0.02,0.01667,"        \
    "0.01333,0.01,0.006667,0.003333 "                                                              \
    "weights3=0.01875,0.0175,0.01625,0.015,0.01375,0.0125,0.01125,0.01,0.00875,0.0075,"            \
    "0.00625,0.005,0.00375,0.0025,0.00125 "                                                        \
    "speed_window=4 speed_lag=1 form=incremental"

/* a noisy wobble at a speed (rad/s), with positions of its own */
static qf_sample wobble(int i, uint64_t *st, const void *arg)
{
    const double speed = *(const double *)arg;
    qf_sample s = tu_wobble(i, st, speed, 0.01, 0, 0);
    s.flags |= QF_SAMPLE_POSITION;
    s.p = (qf_vec3){(float)(0.3 * sin(0.01 * i * speed)), (float)(0.001 * i), -1.5f};
    return s;
}

/* text through both builds: statuses identical, the angle and position
 * differences bounded */
static void compare_with_float(const char *text, double speed, double max_angle, double max_pos)
{
    const tu_fx_diff d = tu_fx_vs_float(text, 1500, wobble, &speed);
    assert_true(d.ok > 1400);
    assert_true(d.angle <= max_angle);
    assert_true(d.position <= max_pos);
}

static void test_matches_float(void **state)
{
    (void)state;
    /* slow to fast: every segment of the four knots is visited */
    compare_with_float(FIT, 0.5, 4e-6, 4e-6);
    compare_with_float(FIT, 4.0, 4e-6, 4e-6);
    /* the generator's defaults (2 knots, 16 offsets), int32 tangent sums */
    compare_with_float("adaptive form=incremental", 2.0, 4e-6, 4e-6);
    /* look-ahead 12: sum |B| = 12.4 > 9.9, the int64 tangent sums; predictor after it */
    compare_with_float("adaptive form=incremental ahead=12", 2.0, 4e-6, 1e-5);
    compare_with_float("adaptive form=incremental ahead=2 predict=1 trace=5", 2.0, 4e-6, 1e-5);
    /* one knot: no blend */
    compare_with_float("adaptive knots=1 weights0=0.3,0.2,0.1 speed_window=2 form=incremental", 2.0,
                       4e-6, 4e-6);
}

/* About a fixed axis at a constant rate the incremental form is exact and
 * the straight-line weights read `ahead` samples ahead: out_i = q_{i+2}
 * for ahead=2 (whatever the blend), an answer that needs no filter code. */
static void test_constant_rate_reads_ahead(void **state)
{
    (void)state;
    static qf_fx_chain fx;
    qf_config c = tu_config("adaptive form=incremental ahead=2 speed_lo=0.5 speed_hi=2");
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_OK);
    const double rate = 0.02; /* rad per sample: 1.15 deg, between the knots */
    double worst = 0;
    for (int i = 0; i < 200; i++) {
        qf_sample s =
            tu_sample(1000 + (int64_t)i * 8333333, tu_axis_angle(0.2, -0.5, 0.8, rate * i));
        qf_pose out;
        const qf_status st = qf_fx_chain_step_float(&fx, &s, &out);
        assert_int_equal(st, i < 16 ? QF_WARMUP : QF_OK);
        if (i < 16) continue;
        worst = fmax(worst, tu_angle(out.q, tu_axis_angle(0.2, -0.5, 0.8, rate * (i + 2))));
    }
    print_message("constant rate, ahead 2: max %.2e rad from q_{i+2}\n", worst);
    assert_true(worst < 2e-6);
}

static void test_settings_bounds(void **state)
{
    (void)state;
    static qf_fx_chain fx;
    qf_config c = tu_config("adaptive"); /* form=direct: no fixed-point build */
    assert_int_equal(qf_fx_family_supported(c.family), 1);
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_ERR_PARAM);
    c = tu_config("adaptive form=direct");
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_ERR_PARAM);
    c = tu_config("adaptive form=incremental");
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_OK);
    /* B_0 = -A_1: |B| < 7.99 */
    c = tu_config("adaptive knots=1 weights0=7.9 speed_window=1 form=incremental");
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_OK);
    c = tu_config("adaptive knots=1 weights0=8 speed_window=1 form=incremental");
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_ERR_PARAM);
    /* B = -(6, 5, ..., 1) x 0.5: sum |B| = 10.5 in 9.9..15.9, int64 sums */
    c = tu_config("adaptive knots=1 weights0=0.5,0.5,0.5,0.5,0.5,0.5 form=incremental");
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_OK);
    assert_int_equal(fx.f.adaptive.sum32, 0);
    /* ... x 1: sum |B| = 21 */
    c = tu_config("adaptive knots=1 weights0=1,1,1,1,1,1 form=incremental");
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_ERR_PARAM);
    c = tu_config("adaptive form=incremental ahead=12"); /* sum |B| = 12.4 */
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_OK);
    assert_int_equal(fx.f.adaptive.sum32, 0);
    c = tu_config("adaptive form=incremental ahead=16"); /* sum |B| = 16.1 */
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_ERR_PARAM);
    c = tu_config(FIT); /* sum |B| = 5.1 at knot 0 */
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_OK);
    assert_int_equal(fx.f.adaptive.sum32, 1);
    assert_int_equal(fx.f.adaptive.n, 15);
    /* the family's own API */
    qf_fx_adaptive f;
    assert_int_equal(qf_fx_adaptive_init(&f, NULL), QF_OK); /* float defaults, incremental */
    assert_int_equal(f.n, 16);
    qf_fx_adaptive_settings s = qf_adaptive_defaults;
    assert_int_equal(qf_fx_adaptive_init(&f, &s), QF_ERR_PARAM); /* direct */
    assert_int_equal(qf_fx_adaptive_set(&s, "form", "incremental"), QF_OK);
    assert_int_equal(qf_fx_adaptive_set(&s, "nonsense", "1"), QF_ERR_PARAM);
    assert_int_equal(qf_fx_adaptive_init(&f, &s), QF_OK);
    assert_int_equal(qf_fx_adaptive_init(NULL, &s), QF_ERR_NULL);
    qf_fx_pose o;
    assert_int_equal(qf_fx_adaptive_step(&f, NULL, &o), QF_ERR_NULL);
    qf_fx_adaptive_reset(NULL);
}

/* Rejections repeat the last output and leave the state alone; a reset
 * restarts exactly (the same outputs again). */
static void test_reset_and_rejections(void **state)
{
    (void)state;
    static qf_fx_chain fx;
    qf_config c = tu_config(FIT);
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_OK);
    uint64_t st = 7;
    qf_sample in[60];
    for (int i = 0; i < 60; i++)
        in[i] = tu_wobble(i, &st, 3.0, 0.01, 0, 0);
    qf_pose first[60], again[60];
    qf_status s1[60], s2[60];
    for (int i = 0; i < 60; i++) {
        s1[i] = qf_fx_chain_step_float(&fx, &in[i], &first[i]);
        if (i == 30) { /* a rejection in the middle: the previous output again */
            qf_sample bad = in[i];
            bad.t_ns -= 1; /* time going backwards */
            qf_pose o;
            assert_int_equal(qf_fx_chain_step_float(&fx, &bad, &o), QF_REJECT_TIME);
            assert_memory_equal(&o, &first[i], sizeof o);
        }
    }
    qf_fx_chain_reset(&fx);
    for (int i = 0; i < 60; i++)
        s2[i] = qf_fx_chain_step_float(&fx, &in[i], &again[i]);
    for (int i = 0; i < 60; i++) {
        assert_int_equal(s1[i], s2[i]);
        assert_memory_equal(&first[i], &again[i], sizeof first[i]);
    }
    assert_int_equal(s1[0], QF_WARMUP);
    assert_int_equal(s1[15], QF_OK); /* window 16 */
}

/* 179.9-degree steps about a wandering axis and exact 180-degree flips
 * with random sign (max_jump = pi admits them: speeds beyond the last knot,
 * tangents of several rad), positions at +-2047 m alternating (the
 * differences, 4094 m, saturate in Q11.20): statuses as the float build's,
 * outputs unit and finite, positions inside Q11.20 without a sign change
 * (run under ASan + UBSan by make test-asan: no overflow). */
static void test_extremes(void **state)
{
    (void)state;
    const char *texts[] = {
        "adaptive form=incremental max_jump=3.14159",
        "adaptive form=incremental ahead=12 max_jump=3.14159 predict=64 trace=64",
        FIT " max_jump=3.14159"};
    static qf_chain fl;
    static qf_fx_chain fx;
    for (unsigned k = 0; k < sizeof texts / sizeof texts[0]; k++) {
        qf_config c = tu_config(texts[k]);
        assert_int_equal(qf_chain_init(&fl, &c), QF_OK);
        assert_int_equal(qf_fx_chain_init(&fx, &c), QF_OK);
        uint64_t st = 9;
        qf_quat q = {1, 0, 0, 0};
        double worst = 0;
        for (int i = 0; i < 400; i++) {
            const double a = i % 5 == 0 ? 3.14159265358979 : 3.1398;
            const qf_quat r = tu_mul(q, tu_axis_angle(1.0, tu_rand(&st), 0.3, a));
            const double nr = tu_quat_norm(r);
            q = (qf_quat){(float)(r.w / nr), (float)(r.x / nr), (float)(r.y / nr),
                          (float)(r.z / nr)};
            qf_sample s = tu_sample(1000 + (int64_t)i * 8333333, q);
            if (tu_rand(&st) < 0.5) s.q = (qf_quat){-q.w, -q.x, -q.y, -q.z};
            s.flags = QF_SAMPLE_POSITION;
            s.p = (qf_vec3){(float)(2047.0 * ((i & 1) ? 1 : -1)), 2047.9f, -2047.9f};
            qf_pose pa, pb;
            const qf_status sa = qf_chain_step(&fl, &s, &pa);
            const qf_status sb = qf_fx_chain_step_float(&fx, &s, &pb);
            assert_int_equal(sa, sb);
            assert_pose_finite(&pb);
            assert_true(fabs(tu_quat_norm(pb.q) - 1.0) < 1e-6);
            assert_true(fabsf(pb.p.x) <= 2048.0f && fabsf(pb.p.y) <= 2048.0f);
            assert_true(pb.p.y > 0.0f && pb.p.z < 0.0f);
            worst = fmax(worst, tu_angle(pa.q, pb.q));
        }
        print_message("%-70.70s vs float %.2e rad\n", texts[k], worst);
        /* ahead=12 reaches tangents of ~19 rad (sum |B| = 12.4): beyond
         * Q3.28, exponentiated with the int64 angle reduction (a saturated
         * tangent was 3 rad off here); measured <= 3.9e-6 rad with the
         * horizon 64 */
        assert_true(worst <= 1e-5);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_matches_float),   cmocka_unit_test(test_constant_rate_reads_ahead),
        cmocka_unit_test(test_settings_bounds), cmocka_unit_test(test_reset_and_rejections),
        cmocka_unit_test(test_extremes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
