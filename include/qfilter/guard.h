/* SPDX-License-Identifier: MIT */
/*
 * The input guard: the one place where bad input is handled. Every filter
 * embeds a qf_guard and passes each sample through qf_guard_admit() before
 * touching its own state, so all filters share the same rules:
 *
 *   1. flags & QF_SAMPLE_LOST                     -> QF_REJECT_LOST
 *   2. any NaN/Inf in q, or (when present) a position component that is
 *      NaN, Inf or beyond +-QF_POSITION_MAX       -> QF_REJECT_NONFINITE
 *   3. |q|^2 < 1e-12                              -> QF_REJECT_ZERO
 *   4. | |q| - 1 | > unit_tolerance               -> QF_REJECT_NONUNIT
 *      otherwise q is renormalised to unit length.
 *   5. t_ns <= previous accepted t_ns             -> QF_REJECT_TIME,
 *      except for a restarted timeline: the QF_GUARD_RESTART_RUN-th sample
 *      in a row (below) that lies more than max_gap_ns behind the previous
 *      accepted sample (any amount when max_gap_ns <= 0), each one later
 *      than the one before by at most max_gap_ns   -> QF_RESET_GAP
 *   6. first sample after init/reset              -> QF_WARMUP (start)
 *   7. t_ns - previous t_ns > max_gap_ns          -> QF_RESET_GAP
 *   8. q is sign-aligned with the previous accepted sample (antipodal
 *      flip: silent). Rotation angle from it > max_jump_rad -> QF_RESET_JUMP
 *   9. otherwise                                  -> QF_OK
 *
 * Rejected samples leave the guard untouched, but for the count of rule 5:
 * a sample rejected by the time test that lies more than max_gap_ns behind
 * the previous accepted one is a candidate for a restarted timeline. It
 * extends the current run of candidates if it is later than the run's
 * newest by at most max_gap_ns (a duplicate of the newest changes nothing),
 * else it starts a new run of one. Any accepted sample ends the run; other
 * rejections neither count nor end it. So one far-future timestamp costs
 * QF_GUARD_RESTART_RUN - 1 samples, not the rest of the stream, while
 * duplicates and reordering by up to max_gap_ns stay rejected for ever.
 * For QF_WARMUP (start) and QF_RESET_* the filter must restart its history
 * on the admitted sample.
 *
 * Position range: QF_POSITION_MAX (1e12, metres or any unit) is far beyond
 * any tracking volume (float spacing there is 65 km) and far enough below
 * FLT_MAX (3.4e38) that every filter's linear combinations of positions
 * and the predictor's extrapolation stay finite for every valid setting.
 *
 * Positions: once a sample with QF_SAMPLE_POSITION was accepted since the
 * last (re)start, g->has_position is 1 and every admitted sample carries a
 * position (a sample without one repeats the last). Filters smooth
 * positions only while g->has_position is set, so orientation-only streams
 * pay nothing for them.
 */
#ifndef QFILTER_GUARD_H
#define QFILTER_GUARD_H

#include "qfilter/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Largest accepted |position component| (rule 2). */
#define QF_POSITION_MAX 1.0e12f
/* Samples in a row of a restarted timeline before the guard follows it
 * (rule 5). */
#define QF_GUARD_RESTART_RUN 3

typedef struct qf_guard_settings {
    float unit_tolerance; /* accepted | |q| - 1 | (default 0.05) */
    float max_jump_rad;   /* reset above this rotation between consecutive
                             accepted samples (default pi/2); <= 0: never */
    int64_t max_gap_ns;   /* reset above this interval (default 250 ms);
                             <= 0: never */
} qf_guard_settings;

/* The defaults as an initialiser, for the families' const defaults. */
#define QF_GUARD_DEFAULTS_INIT                                                                     \
    {                                                                                              \
        0.05f, 1.57079632679489662f, 250000000                                                     \
    }

extern const qf_guard_settings qf_guard_defaults;

typedef struct qf_guard {
    qf_guard_settings settings;
    float cos_half_jump; /* cos(max_jump_rad / 2), precomputed at init */
    float norm2_lo;      /* (1 - unit_tolerance)^2 */
    float norm2_hi;      /* (1 + unit_tolerance)^2 */
    uint64_t max_gap_u;  /* max_gap_ns as unsigned; UINT64_MAX when off */
    int started;         /* 0 until the first accepted sample */
    int64_t t_prev_ns;   /* time of the last accepted sample */
    qf_quat q_prev;      /* last accepted orientation, sign-aligned */
    int has_position;    /* a position was seen since the last (re)start */
    qf_vec3 p_prev;      /* last position seen */
    int run;             /* candidates of a restarted timeline in a row (rule 5) */
    int64_t t_run_ns;    /* time of the newest of them */
} qf_guard;

/* QF_OK if the settings are valid (tolerance in (0, 1), max_jump_rad not
 * NaN and <= pi), else QF_ERR_PARAM (QF_ERR_NULL for NULL). */
qf_status qf_guard_check_settings(const qf_guard_settings *s);
/* Validate settings (finite, tolerance in (0, 1), jump <= pi) and reset.
 * NULL settings selects qf_guard_defaults. */
qf_status qf_guard_init(qf_guard *g, const qf_guard_settings *settings);
/* Forget the history: the next accepted sample starts afresh. */
void qf_guard_reset(qf_guard *g);
/* Check one sample. On acceptance (QF_OK, QF_WARMUP, QF_RESET_*) *clean
 * holds the sample with q unit-length and sign-aligned; on rejection *clean
 * is not written. */
qf_status qf_guard_admit(qf_guard *g, const qf_sample *in, qf_sample *clean);

#ifdef __cplusplus
}
#endif
#endif
