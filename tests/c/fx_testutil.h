/* SPDX-License-Identifier: MIT */
/* What the fixed-point tests share: a configuration from settings text, and
 * one run of a configuration through the float and the fixed-point chain
 * side by side (statuses identical, every fixed-point output finite and
 * unit; the largest differences returned for the test's own bounds). */
#ifndef QFILTER_FX_TESTUTIL_H
#define QFILTER_FX_TESTUTIL_H

#include "testutil.h"

#include "qfilter/fx_chain.h"

static inline qf_config tu_config(const char *text)
{
    qf_config c;
    assert_int_equal(qf_config_defaults(&c, QF_FILTER_NONE), QF_OK);
    assert_int_equal(qf_config_parse(&c, text, NULL), QF_OK);
    return c;
}

static inline double tu_quat_norm(qf_quat q)
{
    return sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
}

typedef struct tu_fx_diff {
    double angle;    /* largest angle between the two outputs, rad */
    double position; /* largest position component difference, m */
    int ok;          /* samples answered QF_OK */
} tu_fx_diff;

/* sample i of a test's input; st is the noise state */
typedef qf_sample (*tu_input_fn)(int i, uint64_t *st, const void *arg);

static inline tu_fx_diff tu_fx_vs_float(const char *text, int n, tu_input_fn input, const void *arg)
{
    static qf_chain fl;
    static qf_fx_chain fx;
    const qf_config c = tu_config(text);
    assert_int_equal(qf_chain_init(&fl, &c), QF_OK);
    assert_int_equal(qf_fx_chain_init(&fx, &c), QF_OK);
    uint64_t st = 42;
    tu_fx_diff d = {0.0, 0.0, 0};
    for (int i = 0; i < n; i++) {
        const qf_sample s = input(i, &st, arg);
        qf_pose a, b;
        const qf_status sa = qf_chain_step(&fl, &s, &a);
        const qf_status sb = qf_fx_chain_step_float(&fx, &s, &b);
        assert_int_equal(sa, sb);
        d.ok += sb == QF_OK;
        assert_pose_finite(&b);
        assert_true(fabs(tu_quat_norm(b.q) - 1.0) < 1e-6);
        d.angle = fmax(d.angle, tu_angle(a.q, b.q));
        d.position = fmax(d.position, fabs(a.p.x - b.p.x));
        d.position = fmax(d.position, fabs(a.p.y - b.p.y));
        d.position = fmax(d.position, fabs(a.p.z - b.p.z));
    }
    print_message("%-70.70s max %.2e rad, %.1e m\n", text, d.angle, d.position);
    return d;
}

#endif
