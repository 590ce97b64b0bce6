/* Shared helpers for the cmocka tests. */
#ifndef QF_TESTUTIL_H
#define QF_TESTUTIL_H

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "qfilter/qfilter.h"

/* Rotation angle between two quaternions, double precision, q ~ -q. */
static inline double tu_angle(qf_quat a, qf_quat b)
{
    double d = fabs((double)a.w * b.w + (double)a.x * b.x + (double)a.y * b.y + (double)a.z * b.z);
    double na = sqrt((double)a.w * a.w + (double)a.x * a.x + (double)a.y * a.y + (double)a.z * a.z);
    double nb = sqrt((double)b.w * b.w + (double)b.x * b.x + (double)b.y * b.y + (double)b.z * b.z);
    d /= na * nb;
    if (d > 1.0) d = 1.0;
    return 2.0 * acos(d);
}

static inline int tu_finite_pose(const qf_pose *p)
{
    return isfinite(p->q.w) && isfinite(p->q.x) && isfinite(p->q.y) && isfinite(p->q.z) &&
           isfinite(p->p.x) && isfinite(p->p.y) && isfinite(p->p.z);
}

/* Unit quaternion from axis (normalised here) and angle. */
static inline qf_quat tu_axis_angle(double ax, double ay, double az, double angle)
{
    double n = sqrt(ax * ax + ay * ay + az * az);
    double s = sin(angle / 2) / n;
    qf_quat q = {(float)cos(angle / 2), (float)(ax * s), (float)(ay * s), (float)(az * s)};
    return q;
}

static inline qf_sample tu_sample(int64_t t_ns, qf_quat q)
{
    qf_sample s;
    s.t_ns = t_ns;
    s.q = q;
    s.p.x = s.p.y = s.p.z = 0.0f;
    s.flags = 0;
    return s;
}

/* Deterministic uniform [0,1) generator (xorshift64*), for reproducible tests. */
static inline double tu_rand(uint64_t *state)
{
    uint64_t x = *state;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    *state = x;
    return (double)((x * 2685821657736338717ull) >> 11) / 9007199254740992.0;
}

#define assert_pose_finite(p) assert_true(tu_finite_pose(p))

#endif
