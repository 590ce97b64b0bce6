/* SPDX-License-Identifier: MIT */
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

/* Hamilton product written out in the test (independent of the library's
 * qf_quat_mul, whose fixed-point and float twins the tests compare). */
static inline qf_quat tu_mul(qf_quat a, qf_quat b)
{
    qf_quat r = {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
                 a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
                 a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
                 a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
    return r;
}

/* Smooth wobbling motion at 120 Hz (speed rad/s about a drifting axis) with
 * random tangent noise of up to `noise` rad, an antipodal flip every 7th
 * sample (silent by the guard's rule) and positions; `jitter` adds up to
 * 1 ms of random sample-time jitter, and with no_position_every = K > 0
 * every K-th sample (i % K == K / 2) carries no position. */
static inline qf_sample tu_wobble(int i, uint64_t *st, double speed, double noise, int jitter,
                                  int no_position_every)
{
    double t = i / 120.0;
    double ax = sin(0.7 * t) + 0.2, ay = cos(0.3 * t), az = 0.5;
    double angle = speed * t + 0.3 * sin(2.0 * t);
    qf_quat q = tu_axis_angle(ax, ay, az, angle);
    qf_quat n = tu_axis_angle(tu_rand(st) - 0.5, tu_rand(st) - 0.5, tu_rand(st) - 0.5 + 1e-3,
                              noise * tu_rand(st));
    qf_quat r = tu_mul(q, n);
    if (i % 7 == 3) r = (qf_quat){-r.w, -r.x, -r.y, -r.z};
    int64_t t_ns = 1000000 + (int64_t)i * 8333333;
    if (jitter) t_ns += (int64_t)(tu_rand(st) * 1e6);
    qf_sample s = tu_sample(t_ns, r);
    s.flags = no_position_every > 0 && i % no_position_every == no_position_every / 2
                  ? 0
                  : QF_SAMPLE_POSITION;
    s.p = (qf_vec3){(float)sin(t), (float)(0.5 * cos(t)), (float)(1.6 + 0.01 * t)};
    return s;
}

#define assert_pose_finite(p) assert_true(tu_finite_pose(p))

#endif
