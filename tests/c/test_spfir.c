/* SPDX-License-Identifier: MIT */
#include <string.h>

#include "testutil.h"
#include "fir_reference.h"

#define MS 1000000LL

/* Smooth wandering rotation: each step turns by a slowly varying small
 * rotation (up to ~3 degrees). */
static void smooth_sequence(qf_quat *q, int n, uint64_t seed)
{
    uint64_t st = seed;
    ref_quat r = {1, 0, 0, 0};
    double w[3] = {0.01, -0.02, 0.015};
    for (int i = 0; i < n; i++) {
        for (int d = 0; d < 3; d++)
            w[d] = 0.9 * w[d] + 0.006 * (tu_rand(&st) - 0.5);
        r = ref_mul(r, ref_exp(w));
        q[i] = ref_to(r);
    }
}

static qf_spfir make(const char *kernel, int future)
{
    qf_spfir_settings s = qf_spfir_defaults;
    if (kernel) assert_int_equal(qf_spfir_set(&s, "kernel", kernel), QF_OK);
    s.future = future;
    qf_spfir f;
    assert_int_equal(qf_spfir_init(&f, &s), QF_OK);
    return f;
}

static void test_defaults_and_null(void **state)
{
    qf_spfir f;
    assert_int_equal(qf_spfir_init(&f, NULL), QF_OK);
    assert_int_equal(f.fir.past, 2);
    assert_int_equal(f.fir.future, 2);
    assert_float_equal(f.a[2], 6.0 / 16, 1e-7);
    assert_int_equal(qf_spfir_init(NULL, NULL), QF_ERR_NULL);
    qf_sample in = tu_sample(1, QF_QUAT_IDENTITY);
    qf_pose out;
    assert_int_equal(qf_spfir_step(&f, NULL, &out), QF_ERR_NULL);
    assert_int_equal(qf_spfir_step(&f, &in, NULL), QF_ERR_NULL);
    assert_int_equal(qf_spfir_set(NULL, "future", "1"), QF_ERR_NULL);
    qf_spfir_reset(NULL);
}

static void test_b_mask_fig_3_3(void **state)
{
    /* a sums to 2 here: the mask is built from the normalised kernel */
    qf_spfir f = make("0.2,0.3,0.6,0.5,0.4", -1);
    const double a[] = {0.1, 0.15, 0.3, 0.25, 0.2};
    for (int k = 0; k < 5; k++)
        assert_float_equal(f.a[k], a[k], 1e-7);
    assert_float_equal(f.b[0], -a[0], 1e-7);
    assert_float_equal(f.b[1], -(a[0] + a[1]), 1e-7);
    assert_float_equal(f.b[2], a[3] + a[4], 1e-7);
    assert_float_equal(f.b[3], a[4], 1e-7);
}

static void test_matches_absolute_form(void **state)
{
    /* eq. 3.10-3.12 (what the library runs) against eq. 3.4/3.8 in double,
     * including the warm-up outputs built from the held first sample */
    const char *kernels[] = {"1,4,6,4,1", "1,6,15,20,15",     "1,2,3,4", "0.5,-0.2,1,0.7",
                             "3",         "1,3,7,3,1,2,5,1,1"};
    const int futures[] = {-1, 1, -1, 0, -1, 3};
    enum { N = 200 };
    qf_quat seq[N];
    ref_quat rseq[N];
    smooth_sequence(seq, N, 7);
    for (int i = 0; i < N; i++)
        rseq[i] = ref_from(seq[i]);
    for (size_t k = 0; k < sizeof kernels / sizeof kernels[0]; k++) {
        qf_spfir f = make(kernels[k], futures[k]);
        double a[QF_MAX_TAPS];
        for (int j = 0; j < f.fir.n; j++)
            a[j] = f.a[j];
        double worst = 0;
        for (int i = 0; i < N; i++) {
            qf_sample in = tu_sample((i + 1) * MS, seq[i]);
            qf_pose out;
            qf_status st = qf_spfir_step(&f, &in, &out);
            assert_int_equal(st, i + 1 < f.fir.n ? QF_WARMUP : QF_OK);
            ref_quat want = ref_lee_shin(rseq, i - f.fir.future, a, f.fir.n, f.fir.past);
            double err = ref_angle(want, out.q);
            if (err > worst) worst = err;
        }
        print_message("kernel %s: worst %.3g rad\n", kernels[k], worst);
        assert_true(worst < 1e-6);
    }
}

static void test_large_steps_match_absolute_form(void **state)
{
    /* 25-75 degrees a step: the log/exp beyond the small-angle fast paths */
    enum { N = 60 };
    qf_quat seq[N];
    ref_quat rseq[N];
    uint64_t rs = 5;
    ref_quat r = {1, 0, 0, 0};
    for (int i = 0; i < N; i++) {
        double w[3] = {0.2 + 0.2 * tu_rand(&rs), 0.1 * tu_rand(&rs), 0.3 * tu_rand(&rs) - 0.05};
        r = ref_mul(r, ref_exp(w));
        seq[i] = ref_to(r);
        rseq[i] = ref_from(seq[i]);
    }
    qf_spfir f = make("1,4,6,4,1", -1);
    double a[5];
    for (int k = 0; k < 5; k++)
        a[k] = f.a[k];
    for (int i = 0; i < N; i++) {
        qf_sample in = tu_sample((i + 1) * MS, seq[i]);
        qf_pose out;
        assert_int_equal(qf_spfir_step(&f, &in, &out), i < 4 ? QF_WARMUP : QF_OK);
        assert_true(ref_angle(ref_lee_shin(rseq, i - 2, a, 5, 2), out.q) < 1e-6);
    }
}

static void test_delay_is_r(void **state)
{
    /* a delta kernel a_0 = 1 with R future taps reproduces the input R
     * samples late; the first R outputs are the held first sample */
    enum { N = 40 };
    qf_quat seq[N];
    smooth_sequence(seq, N, 3);
    const char *kernels[] = {"0,0,1,0,0", "0,0,0,1,0", "0,1,0,0,0", "1"};
    const int futures[] = {-1, 1, 3, -1};
    const int delays[] = {2, 1, 3, 0};
    for (int k = 0; k < 4; k++) {
        qf_spfir f = make(kernels[k], futures[k]);
        assert_int_equal(f.fir.future, delays[k]);
        for (int i = 0; i < N; i++) {
            qf_sample in = tu_sample((i + 1) * MS, seq[i]);
            qf_pose out;
            qf_spfir_step(&f, &in, &out);
            int src = i - delays[k] < 0 ? 0 : i - delays[k];
            assert_true(tu_angle(out.q, seq[src]) < 1e-6);
        }
    }
    /* an impulse through the binomial kernel peaks R samples after it */
    qf_spfir f = make("1,4,6,4,1", -1);
    qf_quat bump = tu_axis_angle(0, 0, 1, 0.2);
    double peak = 0;
    int peak_at = -1;
    for (int i = 0; i < 20; i++) {
        qf_sample in = tu_sample((i + 1) * MS, i == 10 ? bump : QF_QUAT_IDENTITY);
        qf_pose out;
        qf_spfir_step(&f, &in, &out);
        double ang = tu_angle(out.q, QF_QUAT_IDENTITY);
        if (i < 10) assert_true(ang < 1e-7);
        if (ang > peak) peak = ang, peak_at = i;
    }
    assert_int_equal(peak_at, 12);
    assert_float_equal(peak, 0.2 * 6 / 16, 1e-5);
}

static void test_warmup_outputs(void **state)
{
    qf_spfir f = make(NULL, -1);
    qf_quat q0 = tu_axis_angle(1, 0, 0, 0.3);
    qf_sample in = tu_sample(1 * MS, q0);
    qf_pose out;
    assert_int_equal(qf_spfir_step(&f, &in, &out), QF_WARMUP);
    assert_true(tu_angle(out.q, q0) < 1e-7);
    /* still at q0: the held virtual history keeps the output at q0 */
    for (int i = 2; i <= 4; i++) {
        in.t_ns = i * MS;
        assert_int_equal(qf_spfir_step(&f, &in, &out), QF_WARMUP);
        assert_true(tu_angle(out.q, q0) < 1e-7);
    }
    in.t_ns = 5 * MS;
    assert_int_equal(qf_spfir_step(&f, &in, &out), QF_OK);
    /* a one-tap kernel has no warm-up */
    qf_spfir g = make("1", -1);
    in.t_ns = 1;
    assert_int_equal(qf_spfir_step(&g, &in, &out), QF_OK);
    /* reset restarts the warm-up */
    qf_spfir_reset(&f);
    in.t_ns = 1;
    assert_int_equal(qf_spfir_step(&f, &in, &out), QF_WARMUP);
}

static void test_bad_settings(void **state)
{
    qf_spfir f;
    qf_spfir_settings s = qf_spfir_defaults;
    s.length = 0;
    assert_int_equal(qf_spfir_init(&f, &s), QF_ERR_PARAM);
    s.length = QF_MAX_TAPS + 1;
    assert_int_equal(qf_spfir_init(&f, &s), QF_ERR_PARAM);
    s = qf_spfir_defaults;
    s.future = 5;
    assert_int_equal(qf_spfir_init(&f, &s), QF_ERR_PARAM);
    s.future = -2;
    assert_int_equal(qf_spfir_init(&f, &s), QF_ERR_PARAM);
    s = qf_spfir_defaults;
    s.kernel[0] = NAN;
    assert_int_equal(qf_spfir_init(&f, &s), QF_ERR_PARAM);
    s = qf_spfir_defaults;
    assert_int_equal(qf_spfir_set(&s, "kernel", "1,-2,1"), QF_OK);
    assert_int_equal(qf_spfir_init(&f, &s), QF_ERR_PARAM);
    s = qf_spfir_defaults;
    s.guard.unit_tolerance = 2.0f;
    assert_int_equal(qf_spfir_init(&f, &s), QF_ERR_PARAM);
    s = qf_spfir_defaults;
    assert_int_equal(qf_spfir_set(&s, "nosuch", "1"), QF_ERR_PARAM);
    assert_int_equal(qf_spfir_set(&s, "future", "abc"), QF_ERR_PARAM);
    assert_int_equal(qf_spfir_set(&s, "asymmetric", "5"), QF_ERR_PARAM);
    assert_int_equal(qf_spfir_set(&s, "asymmetric", "4"), QF_OK);
    assert_int_equal(qf_spfir_init(&f, &s), QF_OK);
    assert_int_equal(f.fir.past, 3);
    assert_int_equal(f.fir.future, 1);
}

static void test_positions(void **state)
{
    qf_spfir f = make(NULL, -1);
    qf_pose out;
    /* orientation only first: position output stays zero */
    qf_sample in = tu_sample(MS, QF_QUAT_IDENTITY);
    assert_int_equal(qf_spfir_step(&f, &in, &out), QF_WARMUP);
    assert_true(out.p.x == 0 && out.p.y == 0 && out.p.z == 0);
    /* first position: its history starts held at that position */
    for (int i = 2; i < 40; i++) {
        in.t_ns = i * MS;
        in.flags = QF_SAMPLE_POSITION;
        in.p = (qf_vec3){0.5f + 0.01f * i, -0.02f * i, 1.0f};
        qf_spfir_step(&f, &in, &out);
        /* sum_m a_m p_{c+m} with positions before the first one held at
         * it; once the window is real, linear motion comes out as p_{i-R} */
        double x = 0, y = 0;
        for (int k = 0; k < 5; k++) {
            int j = i - 4 + k < 2 ? 2 : i - 4 + k;
            x += f.a[k] * (0.5 + 0.01 * j);
            y += f.a[k] * (-0.02 * j);
        }
        if (i >= 6) assert_float_equal(x, 0.5 + 0.01 * (i - 2), 1e-9);
        assert_float_equal(out.p.x, x, 1e-5);
        assert_float_equal(out.p.y, y, 1e-5);
        assert_float_equal(out.p.z, 1.0f, 1e-6);
    }
    /* a sample without a position repeats the last one */
    in.t_ns = 40 * MS;
    in.flags = 0;
    for (int i = 0; i < 5; i++) {
        in.t_ns += MS;
        qf_spfir_step(&f, &in, &out);
    }
    assert_float_equal(out.p.x, 0.5f + 0.01f * 39, 1e-5);
    /* step response of the binomial kernel: the step at sample 5 passes
     * half-way at sample 5 + R = 7 */
    qf_spfir g = make(NULL, -1);
    const double want[] = {0, 0, 0, 0, 0, 1 / 16.0, 5 / 16.0, 11 / 16.0, 15 / 16.0, 1, 1};
    for (int i = 0; i < 11; i++) {
        qf_sample s = tu_sample((i + 1) * MS, QF_QUAT_IDENTITY);
        s.flags = QF_SAMPLE_POSITION;
        s.p.x = i >= 5 ? 1.0f : 0.0f;
        qf_spfir_step(&g, &s, &out);
        assert_float_equal(out.p.x, want[i], 1e-6);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults_and_null),
        cmocka_unit_test(test_b_mask_fig_3_3),
        cmocka_unit_test(test_matches_absolute_form),
        cmocka_unit_test(test_delay_is_r),
        cmocka_unit_test(test_large_steps_match_absolute_form),
        cmocka_unit_test(test_warmup_outputs),
        cmocka_unit_test(test_bad_settings),
        cmocka_unit_test(test_positions),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
