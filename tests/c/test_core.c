/* SPDX-License-Identifier: MIT */
/* The shared core: status vocabulary, settings parsers, the registry/chain,
 * the identity filter and the velocity-extrapolation predictor (thesis
 * §4.3.2). */
#include <stdio.h>
#include <string.h>

#include "parse.h"
#include "qfilter/fx_chain.h"
#include "testutil.h"

#define DT_NS 8333333

static void test_status_vocabulary(void **state)
{
    const char *names[] = {
        "ok",          "warmup",         "reset_jump",  "reset_gap",  "reject_nonfinite",
        "reject_zero", "reject_nonunit", "reject_time", "reject_lost"};
    for (int s = 0; s <= QF_REJECT_LOST; s++) {
        assert_string_equal(qf_status_str((qf_status)s), names[s]);
        assert_int_equal(qf_status_is_reject((qf_status)s), s >= QF_REJECT_NONFINITE);
        assert_int_equal(qf_status_is_reset((qf_status)s), s == QF_RESET_JUMP || s == QF_RESET_GAP);
        assert_int_equal(qf_status_is_error((qf_status)s), 0);
    }
    assert_string_equal(qf_status_str(QF_ERR_NULL), "err_null");
    assert_string_equal(qf_status_str(QF_ERR_PARAM), "err_param");
    assert_string_equal(qf_status_str(QF_ERR_ABI), "err_abi");
    assert_true(qf_status_is_error(QF_ERR_NULL) && qf_status_is_error(QF_ERR_PARAM) &&
                qf_status_is_error(QF_ERR_ABI));
    assert_string_equal(qf_status_str((qf_status)99), "unknown");
}

/* The ABI-checked entry points (qfilter/version.h): the caller's build values
 * must be the library's; any difference is QF_ERR_ABI, nothing written but
 * the chain's unusable mark. */
static void test_version_and_abi(void **state)
{
    char v[32];
    snprintf(v, sizeof v, "%d.%d.%d", QF_VERSION_MAJOR, QF_VERSION_MINOR, QF_VERSION_PATCH);
    assert_string_equal(v, QF_VERSION_STRING);
    assert_string_equal(qf_version(), QF_VERSION_STRING);
    assert_int_equal(qf_max_taps(), QF_MAX_TAPS);
    assert_int_equal(qf_max_trace(), QF_MAX_TRACE);
    assert_int_equal(qf_abi_version(), QF_ABI_VERSION);
    assert_int_equal(qf_abi_check(), QF_OK);
    assert_int_equal(qf_abi_check_(QF_ABI_VERSION + 1, QF_MAX_TAPS, QF_MAX_TRACE), QF_ERR_ABI);
    assert_int_equal(qf_abi_check_(QF_ABI_VERSION, 9, QF_MAX_TRACE), QF_ERR_ABI);
    assert_int_equal(qf_abi_check_(QF_ABI_VERSION, QF_MAX_TAPS, 5), QF_ERR_ABI);

    static qf_config c, before;
    static qf_chain ch;
    assert_int_equal(qf_config_defaults(&c, QF_FILTER_SPFIR), QF_OK);
    before = c;
    assert_int_equal(
        qf_config_defaults_abi(&c, QF_FILTER_NONE, QF_ABI_VERSION, 9, QF_MAX_TRACE, sizeof c),
        QF_ERR_ABI);
    assert_int_equal(
        qf_config_set_abi(&c, "future", "1", QF_ABI_VERSION, QF_MAX_TAPS, QF_MAX_TRACE, 100),
        QF_ERR_ABI);
    size_t err = 7;
    assert_int_equal(qf_config_parse_abi(&c, "des", &err, QF_ABI_VERSION, QF_MAX_TAPS,
                                         QF_MAX_TRACE - 1, sizeof c),
                     QF_ERR_ABI);
    assert_int_equal(err, 0);
    assert_memory_equal(&c, &before, sizeof c);
    assert_int_equal(qf_chain_init_abi(&ch, &c, QF_ABI_VERSION, QF_MAX_TAPS, QF_MAX_TRACE,
                                       sizeof ch - 4, sizeof c),
                     QF_ERR_ABI);
    qf_sample s = {1000, {1.0f, 0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}, 0};
    qf_pose out;
    assert_int_equal(qf_chain_step(&ch, &s, &out), QF_ERR_PARAM); /* marked unusable */
    assert_int_equal(qf_chain_peek(&ch, 1.0f, &out), QF_ERR_PARAM);
    assert_int_equal(qf_chain_init(&ch, &c), QF_OK); /* the macro passes ours */
    assert_int_equal(qf_chain_step(&ch, &s, &out), QF_WARMUP);
    assert_int_equal(
        qf_chain_init_abi(&ch, &c, QF_ABI_VERSION, 9, QF_MAX_TRACE, sizeof ch, sizeof c),
        QF_ERR_ABI);
    assert_int_equal(qf_chain_step(&ch, &s, &out), QF_ERR_PARAM);

    static qf_fx_chain fx;
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_OK);
    assert_int_equal(qf_fx_chain_step_float(&fx, &s, &out), QF_WARMUP);
    assert_int_equal(qf_fx_chain_init_abi(&fx, &c, QF_ABI_VERSION, QF_MAX_TAPS, QF_MAX_TRACE,
                                          sizeof fx + 8, sizeof c),
                     QF_ERR_ABI);
    s.t_ns += 8333333;
    assert_int_equal(qf_fx_chain_step_float(&fx, &s, &out), QF_ERR_PARAM); /* marked unusable */
    assert_int_equal(qf_fx_chain_init_abi(&fx, &c, QF_ABI_VERSION + 1, QF_MAX_TAPS, QF_MAX_TRACE,
                                          sizeof fx, sizeof c),
                     QF_ERR_ABI);
}

static void test_parsers(void **state)
{
    float f = 0.0f;
    int i = 0;
    assert_int_equal(qfp_float("2.5", &f), QF_OK);
    assert_true(f == 2.5f);
    const char *bad_floats[] = {"", "x", "1x", "nan", "inf", "1e40", " "};
    for (size_t k = 0; k < sizeof bad_floats / sizeof bad_floats[0]; k++)
        assert_int_equal(qfp_float(bad_floats[k], &f), QF_ERR_PARAM);
    assert_true(f == 2.5f);
    assert_int_equal(qfp_float(NULL, &f), QF_ERR_NULL);
    assert_int_equal(qfp_int("-42", &i), QF_OK);
    assert_int_equal(i, -42);
    assert_int_equal(qfp_int("4.2", &i), QF_ERR_PARAM);
    assert_int_equal(qfp_int("99999999999999999999", &i), QF_ERR_PARAM);
    assert_int_equal(qfp_int("", &i), QF_ERR_PARAM);
    assert_int_equal(qfp_int("1", NULL), QF_ERR_NULL);
    float list[4];
    int n = 0;
    assert_int_equal(qfp_float_list("1,4,6.5", list, 4, &n), QF_OK);
    assert_int_equal(n, 3);
    assert_true(list[0] == 1.0f && list[1] == 4.0f && list[2] == 6.5f);
    assert_int_equal(qfp_float_list("1,2,3,4,5", list, 4, &n), QF_ERR_PARAM);
    assert_int_equal(qfp_float_list("1,,2", list, 4, &n), QF_ERR_PARAM);
    assert_int_equal(qfp_float_list("1;2", list, 4, &n), QF_ERR_PARAM);
    assert_int_equal(qfp_float_list("1,nan", list, 4, &n), QF_ERR_PARAM);
    assert_int_equal(qfp_float_list(NULL, list, 4, &n), QF_ERR_NULL);
    assert_true(qfp_eq("a", "a") && !qfp_eq("a", "b") && !qfp_eq(NULL, "a"));
}

static void test_quat_api(void **state)
{
    qf_quat a = tu_axis_angle(1, 2, 3, 0.7), b = tu_axis_angle(-1, 0.5, 2, 1.1);
    qf_quat ab = qf_quat_mul(a, b);
    /* between(a, b) = a* b, so a · between(a, b) = b */
    qf_quat back = qf_quat_mul(a, qf_quat_between(a, b));
    assert_true(tu_angle(back, b) < 1e-6);
    qf_quat c = qf_quat_conj(a);
    assert_true(c.w == a.w && c.x == -a.x && c.y == -a.y && c.z == -a.z);
    assert_true(tu_angle(qf_quat_mul(qf_quat_conj(a), ab), b) < 1e-6);
    assert_float_equal(qf_quat_norm(ab), 1.0, 1e-6);
    assert_float_equal(qf_quat_dot(a, a), 1.0, 1e-6);
    /* log is the half-angle vector; exp inverts it */
    qf_vec3 l = qf_quat_log(tu_axis_angle(0, 0, 1, 0.8));
    assert_float_equal(l.z, 0.4, 1e-6);
    assert_true(l.x == 0.0f && l.y == 0.0f);
    assert_true(tu_angle(qf_quat_exp(qf_quat_log(a)), a) < 1e-6);
    qf_vec3 zero = {0, 0, 0};
    qf_quat e = qf_quat_exp(zero);
    assert_true(e.w == 1.0f && e.x == 0.0f);
    qf_quat neg = {-a.w, -a.x, -a.y, -a.z}; /* log takes the shortest rotation */
    qf_vec3 ln = qf_quat_log(neg), la = qf_quat_log(a);
    assert_float_equal(ln.x, la.x, 1e-6);

    qf_quat out;
    qf_quat big = {3e30f, 4e30f, 0, 0};
    assert_int_equal(qf_quat_normalize(big, &out), QF_OK);
    assert_float_equal(out.w, 0.6, 1e-6);
    assert_float_equal(out.x, 0.8, 1e-6);
    qf_quat tiny = {0, 1e-13f, 0, 0};
    assert_int_equal(qf_quat_normalize(tiny, &out), QF_REJECT_ZERO);
    assert_true(out.w == 1.0f);
    qf_quat bad = {NAN, 0, 0, 0};
    assert_int_equal(qf_quat_normalize(bad, &out), QF_REJECT_NONFINITE);
    assert_int_equal(qf_quat_normalize(a, NULL), QF_ERR_NULL);
}

static void test_none_filter(void **state)
{
    qf_none f;
    assert_int_equal(qf_none_init(&f, NULL), QF_OK);
    qf_pose out;
    qf_sample s = tu_sample(10, tu_axis_angle(0, 1, 0, 0.3));
    s.flags = QF_SAMPLE_POSITION;
    s.p = (qf_vec3){1, 2, 3};
    assert_int_equal(qf_none_step(&f, &s, &out), QF_OK); /* warm-up length 1 */
    assert_memory_equal(&out.q, &s.q, sizeof s.q);
    assert_true(out.p.z == 3.0f);
    qf_sample r = s; /* repeated timestamp: previous output */
    r.q = QF_QUAT_IDENTITY;
    assert_int_equal(qf_none_step(&f, &r, &out), QF_REJECT_TIME);
    assert_memory_equal(&out.q, &s.q, sizeof s.q);
    assert_int_equal(qf_none_set(&(qf_none_settings){QF_GUARD_DEFAULTS_INIT}, "x", "1"),
                     QF_ERR_PARAM);
    qf_none_settings bad = qf_none_defaults;
    bad.guard.unit_tolerance = 2.0f;
    assert_int_equal(qf_none_init(&f, &bad), QF_ERR_PARAM);
    assert_int_equal(qf_none_init(NULL, NULL), QF_ERR_NULL);
    assert_int_equal(qf_none_step(&f, NULL, &out), QF_ERR_NULL);
    qf_none_reset(NULL);
}

static qf_config parse_ok(const char *text)
{
    qf_config c;
    size_t pos = 0;
    assert_int_equal(qf_config_defaults(&c, QF_FILTER_NONE), QF_OK);
    assert_int_equal(qf_config_parse(&c, text, &pos), QF_OK);
    return c;
}

static void test_config_parse(void **state)
{
    qf_config c = parse_ok("none predict=2.5 trace=7 trace_weights=uniform\n"
                           "# a comment line\n"
                           "unit_tolerance=0.1 max_jump=1.0\tmax_gap_ms=50");
    assert_int_equal(c.family, QF_FILTER_NONE);
    assert_int_equal(c.predict, 1);
    assert_true(c.predictor.tau == 2.5f && c.predictor.trace == 7);
    assert_int_equal(c.predictor.weights, QF_TRACE_UNIFORM);
    assert_true(c.guard.unit_tolerance == 0.1f && c.guard.max_jump_rad == 1.0f);
    assert_true(c.guard.max_gap_ns == 50000000);
    c = parse_ok("trace_weights=binomial");
    assert_int_equal(c.predictor.weights, QF_TRACE_BINOMIAL);

    /* errors leave the config untouched and point at the bad token */
    const struct {
        const char *text;
        size_t pos;
    } bad[] = {{"none bogus=1", 5}, {"none predict=x", 5}, {"trace_weights=gauss", 0},
               {"none none", 5},    {"nosuch", 0},         {"max_gap_ms=1e10", 0},
               {"max_gap_ms=x", 0}, {"none trace=1.5", 5}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        qf_config before = parse_ok("none predict=1"), d = before;
        size_t pos = 999;
        assert_int_equal(qf_config_parse(&d, bad[i].text, &pos), QF_ERR_PARAM);
        assert_int_equal(pos, bad[i].pos);
        assert_memory_equal(&d, &before, sizeof d);
    }
    char longtok[700];
    memset(longtok, 'a', sizeof longtok - 1);
    longtok[sizeof longtok - 1] = '\0';
    size_t pos = 999;
    assert_int_equal(qf_config_parse(&c, longtok, &pos), QF_ERR_PARAM);
    assert_int_equal(pos, 0);
    assert_int_equal(qf_config_parse(&c, "bad", NULL), QF_ERR_PARAM);
    assert_int_equal(qf_config_parse(NULL, "none", NULL), QF_ERR_NULL);
    assert_int_equal(qf_config_set(&c, NULL, "1"), QF_ERR_NULL);

    qf_family fam;
    assert_int_equal(qf_family_from_name("none", &fam), QF_OK);
    assert_int_equal(fam, QF_FILTER_NONE);
    assert_int_equal(qf_family_from_name("nosuch", &fam), QF_ERR_PARAM);
    assert_int_equal(qf_family_from_name(NULL, &fam), QF_ERR_NULL);
    assert_null(qf_family_name(QF_FILTER_COUNT));
    assert_int_equal(qf_config_defaults(&c, QF_FILTER_COUNT), QF_ERR_PARAM);
    assert_int_equal(qf_config_defaults(NULL, QF_FILTER_NONE), QF_ERR_NULL);
    c.family = QF_FILTER_COUNT;
    assert_int_equal(qf_config_set(&c, "trace", "3"), QF_ERR_PARAM);
}

static void test_chain_errors(void **state)
{
    static qf_chain ch;
    qf_config c = parse_ok("none predict=1 trace=0");
    assert_int_equal(qf_chain_init(&ch, &c), QF_ERR_PARAM);
    c = parse_ok("none unit_tolerance=0");
    assert_int_equal(qf_chain_init(&ch, &c), QF_ERR_PARAM);
    c.family = QF_FILTER_COUNT;
    assert_int_equal(qf_chain_init(&ch, &c), QF_ERR_PARAM);
    assert_int_equal(qf_chain_init(NULL, &c), QF_ERR_NULL);
    c = parse_ok("none");
    assert_int_equal(qf_chain_init(&ch, &c), QF_OK);
    qf_pose out;
    qf_sample s = tu_sample(1, QF_QUAT_IDENTITY);
    assert_int_equal(qf_chain_step(NULL, &s, &out), QF_ERR_NULL);
    assert_int_equal(qf_chain_peek(&ch, 1.0f, &out), QF_ERR_PARAM); /* no predictor */
    assert_int_equal(qf_chain_peek(NULL, 1.0f, &out), QF_ERR_NULL);
    qf_chain_reset(NULL);
    assert_true(qf_chain_sizeof() == sizeof(qf_chain));
    ch.config.family = QF_FILTER_COUNT;
    assert_int_equal(qf_chain_step(&ch, &s, &out), QF_ERR_PARAM);
}

/* §4.3.2: at constant angular and linear velocity the extrapolation
 * f_i exp(τ v̄) is exact once the trace is full. */
static void test_predictor_constant_velocity(void **state)
{
    const char *texts[] = {"none predict=2 trace=5",
                           "none predict=1.5 trace=3 trace_weights=uniform"};
    const float taus[] = {2.0f, 1.5f};
    const int traces[] = {5, 3};
    for (int k = 0; k < 2; k++) {
        static qf_chain ch;
        qf_config c = parse_ok(texts[k]);
        assert_int_equal(qf_chain_init(&ch, &c), QF_OK);
        const double rate = 0.02; /* rad per sample */
        qf_pose out;
        for (int i = 0; i < 40; i++) {
            qf_sample s = tu_sample((int64_t)i * DT_NS, tu_axis_angle(1, -1, 2, rate * i));
            s.flags = QF_SAMPLE_POSITION;
            s.p = (qf_vec3){0.01f * (float)i, 0, 1};
            qf_status st = qf_chain_step(&ch, &s, &out);
            assert_int_equal(st, i < traces[k] ? QF_WARMUP : QF_OK);
            if (i >= traces[k]) {
                qf_quat ahead = tu_axis_angle(1, -1, 2, rate * (i + taus[k]));
                assert_true(tu_angle(out.q, ahead) < 1e-5);
                assert_float_equal(out.p.x, 0.01 * (i + taus[k]), 1e-5);
            }
        }
        /* peek: another horizon, state untouched */
        qf_pose peek, again;
        assert_int_equal(qf_chain_peek(&ch, 4.0f, &peek), QF_OK);
        assert_true(tu_angle(peek.q, tu_axis_angle(1, -1, 2, rate * (39 + 4))) < 1e-5);
        assert_int_equal(qf_chain_peek(&ch, -1.0f, &peek), QF_ERR_PARAM);
        assert_int_equal(qf_chain_peek(&ch, 65.0f, &peek), QF_ERR_PARAM);
        /* a rejected sample repeats the previous output */
        qf_sample bad = tu_sample(39 * DT_NS, QF_QUAT_IDENTITY);
        assert_int_equal(qf_chain_step(&ch, &bad, &again), QF_REJECT_TIME);
        assert_memory_equal(&again, &out, sizeof out);
        /* an upstream reset clears the history: output = input */
        qf_sample far = tu_sample(40 * DT_NS, tu_axis_angle(0, 0, 1, 3.0));
        assert_int_equal(qf_chain_step(&ch, &far, &again), QF_RESET_JUMP);
        assert_true(tu_angle(again.q, far.q) < 1e-6);
        qf_chain_reset(&ch);
        qf_sample first = tu_sample(0, QF_QUAT_IDENTITY);
        assert_int_equal(qf_chain_step(&ch, &first, &again), QF_WARMUP);
    }
}

static void test_predictor_direct(void **state)
{
    qf_predict p;
    qf_predict_settings s = qf_predict_defaults;
    s.trace = 5;
    assert_int_equal(qf_predict_init(&p, &s), QF_OK);
    const float binomial[] = {1, 4, 6, 4, 1};
    for (int k = 0; k < 5; k++)
        assert_float_equal(p.w[k], binomial[k] / 16.0f, 1e-7);
    qf_pose out, peek;
    assert_int_equal(qf_predict_peek(&p, 1.0f, &peek), QF_OK); /* before start: identity */
    assert_true(peek.q.w == 1.0f);
    qf_pose in = {QF_QUAT_IDENTITY, {0, 0, 0}};
    assert_int_equal(qf_predict_step(&p, QF_ERR_PARAM, &in, &out), QF_ERR_PARAM);
    assert_int_equal(qf_predict_step(&p, QF_OK, NULL, &out), QF_ERR_NULL);
    assert_int_equal(qf_predict_peek(&p, 1.0f, NULL), QF_ERR_NULL);
    qf_predict_reset(NULL);
    const qf_predict_settings bad[] = {{-1.0f, 5, QF_TRACE_BINOMIAL},
                                       {65.0f, 5, QF_TRACE_BINOMIAL},
                                       {NAN, 5, QF_TRACE_BINOMIAL},
                                       {1.0f, 0, QF_TRACE_BINOMIAL},
                                       {1.0f, QF_MAX_TRACE + 1, QF_TRACE_BINOMIAL},
                                       {1.0f, 5, (qf_trace_weights)7}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
        assert_int_equal(qf_predict_init(&p, &bad[i]), QF_ERR_PARAM);
    assert_int_equal(qf_predict_init(NULL, NULL), QF_ERR_NULL);
    assert_int_equal(qf_predict_init(&p, NULL), QF_OK);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_status_vocabulary),
        cmocka_unit_test(test_version_and_abi),
        cmocka_unit_test(test_parsers),
        cmocka_unit_test(test_quat_api),
        cmocka_unit_test(test_none_filter),
        cmocka_unit_test(test_config_parse),
        cmocka_unit_test(test_chain_errors),
        cmocka_unit_test(test_predictor_constant_velocity),
        cmocka_unit_test(test_predictor_direct),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
