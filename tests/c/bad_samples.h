/* SPDX-License-Identifier: MIT */
/* Shared by the filter tests: one generator per kind of bad sample, each
 * derived from the last good sample `prev`. The including test defines
 * DT_NS (its sample interval); a bad sample that is not about time lands
 * half an interval later, so only its own defect gets it rejected. */
#ifndef QF_BAD_SAMPLES_H
#define QF_BAD_SAMPLES_H

#include "testutil.h"

typedef qf_sample (*bad_fn)(const qf_sample *prev);

static qf_sample repeat_ts(const qf_sample *prev)
{
    qf_sample b = *prev; /* same time, a different orientation */
    b.q = tu_axis_angle(0, 1, 0, 0.1);
    return b;
}
static qf_sample repeat_identical(const qf_sample *prev) { return *prev; }
static qf_sample backwards(const qf_sample *prev)
{
    qf_sample b = *prev;
    b.t_ns -= 3 * DT_NS;
    return b;
}
static qf_sample nan_q(const qf_sample *prev)
{
    qf_sample b = *prev;
    b.t_ns += DT_NS / 2;
    b.q.y = NAN;
    return b;
}
static qf_sample inf_p(const qf_sample *prev)
{
    qf_sample b = *prev;
    b.t_ns += DT_NS / 2;
    b.p.z = -INFINITY;
    return b;
}
static qf_sample zero_q(const qf_sample *prev)
{
    qf_sample b = *prev;
    b.t_ns += DT_NS / 2;
    b.q = (qf_quat){0, 0, 0, 0};
    return b;
}
static qf_sample nonunit_q(const qf_sample *prev)
{
    qf_sample b = *prev;
    b.t_ns += DT_NS / 2;
    b.q.w *= 1.2f;
    b.q.x *= 1.2f;
    b.q.y *= 1.2f;
    b.q.z *= 1.2f;
    return b;
}
static qf_sample lost(const qf_sample *prev)
{
    qf_sample b = *prev;
    b.t_ns += DT_NS / 2;
    b.flags |= QF_SAMPLE_LOST;
    return b;
}

#endif
