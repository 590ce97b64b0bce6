/* SPDX-License-Identifier: MIT */
/*
 * qfilter — shared types, status vocabulary and conventions.
 *
 * Conventions (used everywhere in qfilter, stated once here):
 *   - Quaternions are scalar-first (w, x, y, z) and multiply by the Hamilton
 *     product (i*j = k). A unit quaternion q rotates vectors v by q v q*.
 *     q and -q are the same rotation; qfilter treats them as one.
 *   - Angles are in radians. qf_quat_log() returns the HALF-angle vector
 *     (theta/2)·n; an angular velocity is always the FULL-angle vector
 *     theta·n / dt (rad/s), i.e. 2·log(q_a^-1 q_b) / dt.
 *   - Orientations map body-frame vectors to the world frame; angular
 *     displacements log(q_j^-1 q_{j+1}) are in the body frame (thesis §3.1).
 *   - Timestamps are signed 64-bit nanoseconds on any monotonic clock.
 *   - Positions are metres (any unit works; filters are linear in them).
 *   - Filters work per sample: kernels, trace lengths and prediction
 *     horizons are counted in samples (the thesis assumes a constant rate);
 *     only the 1€ filter and the guard's gap check use the timestamps.
 */
#ifndef QFILTER_TYPES_H
#define QFILTER_TYPES_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct qf_quat {
    float w, x, y, z;
} qf_quat;

typedef struct qf_vec3 {
    float x, y, z;
} qf_vec3;

/* qf_sample.flags */
#define QF_SAMPLE_POSITION 0x1u /* p holds a position to be filtered too */
#define QF_SAMPLE_LOST     0x2u /* tracker says tracking is lost: rejected */

/* One tracker measurement. */
typedef struct qf_sample {
    int64_t t_ns;   /* measurement time, ns */
    qf_quat q;      /* orientation, need not be exactly unit */
    qf_vec3 p;      /* position, used when flags & QF_SAMPLE_POSITION */
    uint32_t flags; /* QF_SAMPLE_* */
} qf_sample;

/* One filter output. */
typedef struct qf_pose {
    qf_quat q; /* always unit and finite */
    qf_vec3 p; /* always finite; zero until a position was seen */
} qf_pose;

/*
 * Status vocabulary. Every step returns one; values are stable (they
 * appear in files and on the wire). Outputs are always finite:
 *   accepted (QF_OK, QF_WARMUP, QF_RESET_*): the output is the filter's
 *     response to this sample;
 *   rejected (QF_REJECT_*): the sample was ignored, the filter state is
 *     untouched and the output repeats the previous output (identity and
 *     zero before the first accepted sample);
 *   errors (QF_ERR_*): bad arguments or settings, nothing was done.
 */
typedef enum qf_status {
    QF_OK = 0,               /* filtered normally */
    QF_WARMUP = 1,           /* accepted; history not full yet (first samples
                                after init or a reset) */
    QF_RESET_JUMP = 2,       /* rotation from the previous sample exceeded
                                max_jump: filter restarted on this sample */
    QF_RESET_GAP = 3,        /* time since the previous sample exceeded
                                max_gap, or the timeline restarted behind
                                it (guard.h rule 5): filter restarted on
                                this sample */
    QF_REJECT_NONFINITE = 4, /* NaN or Inf in the quaternion or position,
                                or a position beyond QF_POSITION_MAX */
    QF_REJECT_ZERO = 5,      /* quaternion of (near) zero length */
    QF_REJECT_NONUNIT = 6,   /* | |q| - 1 | above unit_tolerance */
    QF_REJECT_TIME = 7,      /* timestamp repeated or went backwards */
    QF_REJECT_LOST = 8,      /* QF_SAMPLE_LOST set by the tracker */
    QF_ERR_NULL = 16,        /* a required pointer was NULL */
    QF_ERR_PARAM = 17,       /* invalid settings or argument */
    QF_ERR_ABI = 18          /* the caller was compiled with other capacities
                                (QF_MAX_*) or another QF_ABI_VERSION than the
                                library: nothing was done (qfilter/version.h) */
} qf_status;

/* Short lower-case name of a status ("ok", "warmup", "reject_time", ...). */
const char *qf_status_str(qf_status s);
/* 1 for QF_REJECT_*, else 0. */
int qf_status_is_reject(qf_status s);
/* 1 for QF_ERR_*, else 0. */
int qf_status_is_error(qf_status s);
/* 1 for QF_RESET_*, else 0. */
int qf_status_is_reset(qf_status s);

/* Compile-time capacity of every filter; instances are sized by these.
 * Define them the same for the library and every file that includes its
 * headers (CMake and the Makefile pass them; qf_chain_init() checks them,
 * QF_ERR_ABI). Accepted: 5 <= QF_MAX_TAPS <= 255 (the default kernels have
 * 5 taps; the adaptive family's defaults need 17, below that its defaults
 * are QF_ERR_PARAM and it takes explicit kernels), 5 <= QF_MAX_TRACE <= 255
 * (the predictor's default trace is 5). Costs per tap and per trace entry:
 * docs/firmware.md. */
#ifndef QF_MAX_TAPS
#define QF_MAX_TAPS 33 /* kernel length L + R + 1 */
#endif
#ifndef QF_MAX_TRACE
#define QF_MAX_TRACE 64 /* velocity-extrapolation trace length n */
#endif
#if QF_MAX_TAPS < 5 || QF_MAX_TAPS > 255
#error "QF_MAX_TAPS must be in 5..255 (qfilter/types.h)"
#endif
#if QF_MAX_TRACE < 5 || QF_MAX_TRACE > 255
#error "QF_MAX_TRACE must be in 5..255 (qfilter/types.h)"
#endif

#define QF_STATIC_ASSERT(cond, name) typedef char qf_static_assert_##name[(cond) ? 1 : -1]

#ifdef __cplusplus
}
#endif
#endif
