/* SPDX-License-Identifier: MIT */
/* Hostile input through every registered family, with and without the
 * predictor, in the float chain and (for the families it has) the
 * fixed-point chain (issue 15, "the library recovers by itself"):
 *   - a broken timeline (one far-future timestamp, a tracker whose clock
 *     restarts behind) is followed after QF_GUARD_RESTART_RUN samples, and
 *     from the restart on the output is exactly that of a fresh chain;
 *   - duplicates, reordering within max_gap, and far-behind samples that do
 *     not form a consistent timeline stay rejected and leave no trace;
 *   - positions beyond +-QF_POSITION_MAX are rejected, and positions at the
 *     edge of the range give finite outputs in every family;
 *   - every settings key given hostile numbers either fails with
 *     QF_ERR_PARAM or gives a chain whose outputs are finite (the ASan/UBSan
 *     build adds -fsanitize=float-cast-overflow, so a float-to-integer
 *     conversion out of range aborts here). */
#include <float.h>
#include <stdio.h>
#include <string.h>

#include "testutil.h"
#include "qfilter/fx_chain.h"

#define DT_NS      INT64_C(33333333) /* 30 Hz */
#define MAX_GAP_NS INT64_C(250000000)
#define FAR_FUTURE INT64_C(9000000000000000000) /* 9e9 s, the row 50 */
#define N_BEFORE   50

/* ---- one interface over the float and the fixed-point chain ------------ */
typedef struct any_chain {
    int fx;
    qf_chain f;
    qf_fx_chain x;
} any_chain;

static const char *settings_for(qf_family f, int predict, const char *extra)
{
    static char buf[160];
    snprintf(buf, sizeof buf, "%s%s %s", qf_family_name(f), predict ? " predict=1.5 trace=4" : "",
             extra ? extra : "");
    return buf;
}

/* 0 when the fixed-point build lacks the family (nothing to test) */
static int any_init(any_chain *a, int fx, qf_family f, int predict, const char *extra)
{
    if (fx && !qf_fx_family_supported(f)) return 0;
    qf_config c;
    assert_int_equal(qf_config_defaults(&c, QF_FILTER_NONE), QF_OK);
    size_t err = 0;
    assert_int_equal(qf_config_parse(&c, settings_for(f, predict, extra), &err), QF_OK);
    /* the fixed-point adaptive filter has the incremental form only */
    if (fx && f == QF_FILTER_ADAPTIVE)
        assert_int_equal(qf_config_parse(&c, "form=incremental", &err), QF_OK);
    memset(a, 0, sizeof *a);
    a->fx = fx;
    if (fx)
        assert_int_equal(qf_fx_chain_init(&a->x, &c), QF_OK);
    else
        assert_int_equal(qf_chain_init(&a->f, &c), QF_OK);
    return 1;
}

static qf_status any_step(any_chain *a, const qf_sample *s, qf_pose *out)
{
    const qf_status st =
        a->fx ? qf_fx_chain_step_float(&a->x, s, out) : qf_chain_step(&a->f, s, out);
    assert_false(qf_status_is_error(st));
    assert_pose_finite(out);
    assert_true(fabs(sqrt((double)out->q.w * out->q.w + (double)out->q.x * out->q.x +
                          (double)out->q.y * out->q.y + (double)out->q.z * out->q.z) -
                     1.0) < 1e-5);
    return st;
}

/* Smooth head-like motion at 30 Hz with positions, on the timeline t0. */
static qf_sample motion(int i, int64_t t0)
{
    double t = i / 30.0;
    qf_quat q = tu_axis_angle(sin(0.7 * t), 1.0, 0.3 * cos(1.3 * t), 0.8 * sin(2.0 * t));
    qf_sample s = tu_sample(t0 + (int64_t)i * DT_NS, q);
    s.p = (qf_vec3){(float)(0.1 * sin(t)), (float)(0.05 * cos(t)), 1.6f};
    s.flags = QF_SAMPLE_POSITION;
    return s;
}

#define FOR_EVERY_CHAIN(fx, predict, f)                                                            \
    for (int fx = 0; fx <= 1; fx++)                                                                \
        for (int predict = 0; predict <= 1; predict++)                                             \
            for (int f = 0; f < QF_FILTER_COUNT; f++)

/* `ch` and a fresh chain started on motion(i0, t0) agree bit for bit on
 * motion(i0 .. i0 + n - 1, t0): the restart forgot everything. */
static void assert_fresh_from(any_chain *ch, int fx, qf_family f, int predict, const char *extra,
                              int i0, int64_t t0, int n, qf_status first)
{
    static any_chain fresh;
    any_init(&fresh, fx, f, predict, extra);
    for (int i = i0; i < i0 + n; i++) {
        const qf_sample s = motion(i, t0);
        qf_pose a, b;
        const qf_status sa = any_step(ch, &s, &a), sb = any_step(&fresh, &s, &b);
        if (i == i0) {
            assert_int_equal(sa, first);
            assert_true(sb == QF_OK || sb == QF_WARMUP);
        } else {
            assert_int_equal(sa, sb);
        }
        assert_memory_equal(&a, &b, sizeof a);
    }
}

/* ---- the timeline --------------------------------------------------------- */

/* One far-future timestamp (accepted as a gap), then the stream goes on in
 * its own time: QF_GUARD_RESTART_RUN - 1 samples are rejected holding the
 * output, the next restarts the chain with reset_gap, and from there the
 * output is that of a fresh chain. For every size of the jump beyond the
 * gap limit, up to INT64_MAX. */
static void test_far_future_timestamp_recovers(void **state)
{
    static any_chain ch;
    const int64_t t0 = INT64_C(1000000000);
    const int64_t t_last = t0 + (N_BEFORE - 1) * DT_NS;
    const int64_t jumps[] = {MAX_GAP_NS + (QF_GUARD_RESTART_RUN + 1) * DT_NS + 1,
                             INT64_C(1000000000), INT64_C(3600000000000), FAR_FUTURE - t_last,
                             INT64_MAX - t_last};
    FOR_EVERY_CHAIN(fx, predict, f)
    {
        for (size_t j = 0; j < sizeof jumps / sizeof jumps[0]; j++) {
            if (!any_init(&ch, fx, (qf_family)f, predict, NULL)) continue;
            qf_pose out, held;
            for (int i = 0; i < N_BEFORE; i++) {
                const qf_sample s = motion(i, t0);
                any_step(&ch, &s, &out);
            }
            qf_sample far = motion(N_BEFORE, t0);
            far.t_ns = t_last + jumps[j];
            assert_int_equal(any_step(&ch, &far, &held), QF_RESET_GAP);
            for (int k = 1; k < QF_GUARD_RESTART_RUN; k++) {
                const qf_sample s = motion(N_BEFORE + k, t0);
                assert_int_equal(any_step(&ch, &s, &out), QF_REJECT_TIME);
                assert_memory_equal(&out, &held, sizeof out);
            }
            assert_fresh_from(&ch, fx, (qf_family)f, predict, NULL, N_BEFORE + QF_GUARD_RESTART_RUN,
                              t0, 60, QF_RESET_GAP);
        }
    }
}

/* A tracker whose clock starts over behind the last accepted time (by more
 * than max_gap: 0.35 s, 10 s, a day, and all the way down to INT64_MIN) is
 * followed after QF_GUARD_RESTART_RUN samples. */
static void test_restarted_clock_recovers(void **state)
{
    static any_chain ch;
    const int64_t t0 = INT64_C(100000000000);
    const int64_t t_last = t0 + (N_BEFORE - 1) * DT_NS;
    const int64_t restarts[] = {t_last - MAX_GAP_NS - 100000000, t_last - INT64_C(10000000000),
                                t_last - INT64_C(86400000000000), INT64_MIN};
    FOR_EVERY_CHAIN(fx, predict, f)
    {
        for (size_t j = 0; j < sizeof restarts / sizeof restarts[0]; j++) {
            if (!any_init(&ch, fx, (qf_family)f, predict, NULL)) continue;
            qf_pose out, held;
            for (int i = 0; i < N_BEFORE; i++) {
                const qf_sample s = motion(i, t0);
                any_step(&ch, &s, &held);
            }
            for (int k = 0; k < QF_GUARD_RESTART_RUN - 1; k++) {
                const qf_sample s = motion(k, restarts[j]);
                assert_int_equal(any_step(&ch, &s, &out), QF_REJECT_TIME);
                assert_memory_equal(&out, &held, sizeof out);
            }
            assert_fresh_from(&ch, fx, (qf_family)f, predict, NULL, QF_GUARD_RESTART_RUN - 1,
                              restarts[j], 60, QF_RESET_GAP);
        }
    }
}

/* Kinds of time-rejected samples that must never restart the chain. Each
 * is injected (n of them) after sample `at` of the normal stream; the
 * normal stream then goes on, and its outputs are bit-identical to a run
 * that never saw them. */
enum { DUPLICATE, REORDERED, FAR_DESCENDING, FAR_SPARSE, FAR_INTERRUPTED, N_KINDS };

static qf_sample injected(int kind, int k, const qf_sample *last)
{
    qf_sample b = *last;
    b.q = qf_quat_mul(tu_axis_angle(0, 1, 0, 0.05 * (k % 5)), last->q);
    b.p.x += 0.01f * (float)k;
    switch (kind) {
    case DUPLICATE: /* the same time again (and again) */
        break;
    case REORDERED: /* late, but within max_gap, in increasing order */
        b.t_ns = last->t_ns - MAX_GAP_NS + k;
        break;
    case FAR_DESCENDING: /* far behind, but each before the one before */
        b.t_ns = last->t_ns - INT64_C(10000000000) - (int64_t)k * DT_NS;
        break;
    case FAR_SPARSE: /* far behind and increasing, but further apart than max_gap */
        b.t_ns = last->t_ns - INT64_C(1000000000000) + (int64_t)k * (MAX_GAP_NS + 1);
        break;
    }
    return b;
}

static void test_time_rejections_never_restart(void **state)
{
    static any_chain clean, dirty;
    const int64_t t0 = INT64_C(5000000000);
    FOR_EVERY_CHAIN(fx, predict, f)
    {
        for (int kind = 0; kind < N_KINDS; kind++) {
            if (!any_init(&clean, fx, (qf_family)f, predict, NULL)) continue;
            any_init(&dirty, fx, (qf_family)f, predict, NULL);
            int64_t m = 0; /* FAR_INTERRUPTED: one consistent timeline throughout */
            for (int i = 0; i < 200; i++) {
                const qf_sample s = motion(i, t0);
                qf_pose a, b;
                const qf_status sa = any_step(&clean, &s, &a);
                assert_int_equal(any_step(&dirty, &s, &b), sa);
                assert_memory_equal(&a, &b, sizeof a);
                if (i < 40 || (kind != FAR_INTERRUPTED && i % 20 != 0)) continue;
                /* FAR_INTERRUPTED: after every normal sample, one sample
                 * short of a restart on a timeline 12 s behind */
                const int n = kind == FAR_INTERRUPTED ? QF_GUARD_RESTART_RUN - 1 : 50;
                for (int k = 0; k < n; k++) {
                    qf_sample bad = injected(kind, k, &s);
                    if (kind == FAR_INTERRUPTED) bad.t_ns = INT64_C(-7000000000) + m++ * DT_NS;
                    qf_pose held;
                    assert_int_equal(any_step(&dirty, &bad, &held), QF_REJECT_TIME);
                    assert_memory_equal(&held, &b, sizeof held);
                }
            }
        }
    }
}

/* Duplicates and reordering within max_gap leave the whole chain byte for
 * byte as it was (the guard counts only samples far behind). */
static void test_duplicates_and_reordering_leave_state(void **state)
{
    static any_chain ch, before;
    FOR_EVERY_CHAIN(fx, predict, f)
    {
        if (!any_init(&ch, fx, (qf_family)f, predict, NULL)) continue;
        qf_pose out;
        qf_sample s = motion(0, 0);
        for (int i = 0; i < 30; i++) {
            s = motion(i, 0);
            any_step(&ch, &s, &out);
        }
        before = ch;
        for (int kind = DUPLICATE; kind <= REORDERED; kind++)
            for (int k = 0; k < 100; k++) {
                const qf_sample bad = injected(kind, k, &s);
                assert_int_equal(any_step(&ch, &bad, &out), QF_REJECT_TIME);
            }
        assert_memory_equal(&ch, &before, sizeof ch);
    }
}

/* Without a gap limit (max_gap_ms=0) any amount behind counts, and the run
 * is consistent whatever its spacing: QF_GUARD_RESTART_RUN samples in a row
 * behind restart the chain all the same. */
static void test_restart_without_gap_limit(void **state)
{
    static any_chain ch;
    FOR_EVERY_CHAIN(fx, predict, f)
    {
        if (!any_init(&ch, fx, (qf_family)f, predict, "max_gap_ms=0")) continue;
        qf_pose out;
        for (int i = 0; i < N_BEFORE; i++) {
            const qf_sample s = motion(i, INT64_C(1000000000000));
            any_step(&ch, &s, &out);
        }
        qf_sample far = motion(N_BEFORE, INT64_MAX - N_BEFORE * DT_NS);
        assert_int_equal(any_step(&ch, &far, &out), QF_OK); /* no gap limit: no reset */
        for (int k = 0; k < QF_GUARD_RESTART_RUN - 1; k++) {
            const qf_sample s = motion(k, 0);
            assert_int_equal(any_step(&ch, &s, &out), QF_REJECT_TIME);
        }
        assert_fresh_from(&ch, fx, (qf_family)f, predict, "max_gap_ms=0", QF_GUARD_RESTART_RUN - 1,
                          0, 40, QF_RESET_GAP);
    }
}

/* ---- positions -------------------------------------------------------------- */

/* Beyond +-QF_POSITION_MAX (and non-finite) a position is rejected by every
 * family; within it (at the edge, alternating sign, and FLT_MIN-small next
 * to it) every output stays finite, whatever the timing. The fixed-point
 * chain's range is +-2048 m (fx.h): it rejects these as well, and its
 * outputs are finite at its own edge. */
static void test_positions_over_the_float_range(void **state)
{
    static any_chain ch;
    const float beyond[] = {FLT_MAX,  -FLT_MAX, 3e38f,
                            -1e30f,   1e13f,    nextafterf(QF_POSITION_MAX, INFINITY),
                            INFINITY, NAN};
    FOR_EVERY_CHAIN(fx, predict, f)
    {
        if (!any_init(&ch, fx, (qf_family)f, predict, "max_gap_ms=0")) continue;
        const float edge = fx ? 2047.0f : QF_POSITION_MAX;
        uint64_t rng = 11;
        int64_t t = 0;
        qf_pose out, held = {QF_QUAT_IDENTITY, {0, 0, 0}};
        for (int i = 0; i < 300; i++) {
            qf_sample s = motion(i, 0);
            s.t_ns = t;
            t += (i % 3 == 0) ? 1 : (i % 3 == 1) ? INT64_C(86400000000000) : DT_NS;
            const int c = i % 3;
            if (i % 4 == 1) { /* one component beyond the range */
                qf_sample bad = s;
                float *pc = c == 0 ? &bad.p.x : c == 1 ? &bad.p.y : &bad.p.z;
                *pc = beyond[(size_t)i % (sizeof beyond / sizeof beyond[0])];
                assert_int_equal(any_step(&ch, &bad, &out), QF_REJECT_NONFINITE);
                assert_memory_equal(&out, &held, sizeof out);
            }
            const double r = tu_rand(&rng);
            s.p.x = (i & 1) ? edge : -edge;
            s.p.y = r < 0.5 ? -edge : edge * (float)r;
            s.p.z = (i % 5 == 0) ? 1e-38f : -edge;
            const qf_status st = any_step(&ch, &s, &held);
            assert_false(qf_status_is_reject(st));
        }
    }
}

/* ---- settings ----------------------------------------------------------------- */

/* Every key the parser knows (chain keys and each family's, see the family
 * headers), each given hostile numbers: the parse fails with QF_ERR_PARAM,
 * or init fails with QF_ERR_PARAM, or the chain runs with finite outputs.
 * With -fsanitize=float-cast-overflow any conversion of such a value to an
 * integer without a range check aborts this test. */
static void test_hostile_setting_values(void **state)
{
    static const char *const keys[] = {
        "predict",       "trace",      "trace_weights", "unit_tolerance", "max_jump",
        "max_gap_ms",    "kernel",     "future",        "binomial",       "asymmetric",
        "alpha",         "tau",        "interp",        "model",          "process",
        "measure",       "min_cutoff", "beta",          "d_cutoff",       "beta_position",
        "slow",          "fast",       "slow_ramp",     "fast_ramp",      "slow_binomial",
        "fast_binomial", "slow_ahead", "fast_ahead",    "ahead",          "speed_lo",
        "speed_hi",      "speed_lag",  "speed_window",  "knots",          "weights0"};
    static const char *const values[] = {
        "-1e30",       "1e30",   "9.3e18",     "-9.3e18",     "3.4e38",
        "-3.4e38",     "1e-45",  "-0",         "9e9",         "-9e9",
        "9.1e9",       "-9.1e9", "2147483648", "-2147483649", "9223372036854775808",
        "1e300",       "nan",    "inf",        "-inf",        "1e30,1e30",
        "-1e30,1e30,1"};
    static any_chain ch;
    int accepted = 0;
    for (int fx = 0; fx <= 1; fx++) {
        for (int f = 0; f < QF_FILTER_COUNT; f++) {
            if (fx && !qf_fx_family_supported((qf_family)f)) continue;
            for (size_t k = 0; k < sizeof keys / sizeof keys[0]; k++) {
                for (size_t v = 0; v < sizeof values / sizeof values[0]; v++) {
                    char text[128];
                    snprintf(text, sizeof text, "%s %s=%s", qf_family_name((qf_family)f), keys[k],
                             values[v]);
                    qf_config c;
                    qf_config_defaults(&c, QF_FILTER_NONE);
                    const qf_status sp = qf_config_parse(&c, text, NULL);
                    assert_true(sp == QF_OK || sp == QF_ERR_PARAM);
                    if (sp != QF_OK) continue;
                    memset(&ch, 0, sizeof ch);
                    ch.fx = fx;
                    const qf_status si =
                        fx ? qf_fx_chain_init(&ch.x, &c) : qf_chain_init(&ch.f, &c);
                    assert_true(si == QF_OK || si == QF_ERR_PARAM);
                    if (si != QF_OK) continue;
                    accepted++;
                    qf_pose out;
                    for (int i = 0; i < 40; i++) {
                        const qf_sample s = motion(i, 0);
                        any_step(&ch, &s, &out);
                    }
                }
            }
        }
    }
    assert_true(accepted > 0); /* some are legal (e.g. max_gap_ms=9e9): the runs happened */
    /* the gap limit's boundaries: the largest magnitudes convert exactly,
     * one float step beyond is refused */
    qf_config c;
    qf_config_defaults(&c, QF_FILTER_NONE);
    assert_int_equal(qf_config_set(&c, "max_gap_ms", "9e9"), QF_OK);
    assert_true(c.guard.max_gap_ns == (int64_t)((double)9e9f * 1e6));
    assert_int_equal(qf_config_set(&c, "max_gap_ms", "-9e9"), QF_OK);
    assert_true(c.guard.max_gap_ns == -(int64_t)((double)9e9f * 1e6));
    assert_int_equal(qf_config_set(&c, "max_gap_ms", "9.0000006e9"), QF_ERR_PARAM);
    assert_int_equal(qf_config_set(&c, "max_gap_ms", "-9.0000006e9"), QF_ERR_PARAM);
    assert_int_equal(qf_config_set(&c, "max_gap_ms", "-1e30"), QF_ERR_PARAM);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_far_future_timestamp_recovers),
        cmocka_unit_test(test_restarted_clock_recovers),
        cmocka_unit_test(test_time_rejections_never_restart),
        cmocka_unit_test(test_duplicates_and_reordering_leave_state),
        cmocka_unit_test(test_restart_without_gap_limit),
        cmocka_unit_test(test_positions_over_the_float_range),
        cmocka_unit_test(test_hostile_setting_values),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
