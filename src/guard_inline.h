/* SPDX-License-Identifier: MIT */
/*
 * Internal: the guard's admission test, inlined into every filter's step so
 * the common path costs no call and no copy of the sample. The rules are
 * documented in qfilter/guard.h; qf_guard_admit() is the public wrapper.
 */
#ifndef QFILTER_GUARD_INLINE_H
#define QFILTER_GUARD_INLINE_H

#include "qfilter/guard.h"
#include "quat_inline.h"

/* Rejections as a cheap test for the filters' hot paths. */
#define QFI_IS_REJECT(st) ((st) >= QF_REJECT_NONFINITE && (st) <= QF_REJECT_LOST)

/* Slow path: why a squared norm failed the range test (guard.c). */
qf_status qfi_guard_classify(qf_quat q, float n2);

/* Init of both guards (guard.c; settings already checked): the squared
 * norm bounds (1 -+ unit_tolerance)^2 in float, the lower one at least
 * 1e-12, and max_gap as the unsigned bound of the gap test (no gap limit:
 * the largest unsigned interval never exceeds it). */
void qfi_guard_thresholds(const qf_guard_settings *s, float *norm2_lo, float *norm2_hi,
                          uint64_t *max_gap_u);

/* Reset of both guards (g: a qf_guard or qf_fx_guard): not started, no
 * position, the restarted-timeline run empty, the previous sample the
 * identity (identity) at the origin (origin). */
#define QFI_GUARD_RESET(g, identity, origin)                                                       \
    do {                                                                                           \
        (g)->started = 0;                                                                          \
        (g)->t_prev_ns = 0;                                                                        \
        (g)->q_prev = (identity);                                                                  \
        (g)->has_position = 0;                                                                     \
        (g)->p_prev = (origin);                                                                    \
        (g)->run = 0;                                                                              \
        (g)->t_run_ns = 0;                                                                         \
    } while (0)

/* Slow path of rule 5 (guard.h), shared by the float and the fixed-point
 * guard: a sample at t <= t_prev. Returns QF_REJECT_TIME, or QF_RESET_GAP
 * when it is the QF_GUARD_RESTART_RUN-th sample in a row of a consistent
 * timeline behind the accepted one (the guard then restarts on it). Updates
 * only *run and *t_run_ns (the candidate run; reset to 0 on restart). */
qf_status qfi_guard_behind(int64_t t, int64_t t_prev, uint64_t max_gap_u, int *run,
                           int64_t *t_run_ns);

/* The timeline of a started guard (rules 5 and 6, guard.h), for both
 * guards (g: a qf_guard or qf_fx_guard, which both have t_prev_ns,
 * max_gap_u, run and t_run_ns): st = QF_OK, or QF_RESET_GAP after a gap
 * above max_gap or for the sample that completes a run of a restarted
 * timeline; any other sample at t <= t_prev makes the CALLER return
 * QF_REJECT_TIME. A macro, not a function: the admit functions keep the
 * code they had written out (an inline helper cost 2 % on the Cortex-M4F
 * none_fx row). */
#define QFI_GUARD_TIMELINE_OR_RETURN(g, t_ns, st)                                                  \
    do {                                                                                           \
        const int64_t t_ = (t_ns), t_prev_ = (g)->t_prev_ns;                                       \
        (st) = QF_OK;                                                                              \
        if (t_ <= t_prev_) {                                                                       \
            /* behind: rejected, unless it completes a restarted timeline */                       \
            if (qfi_guard_behind(t_, t_prev_, (g)->max_gap_u, &(g)->run, &(g)->t_run_ns) !=        \
                QF_RESET_GAP)                                                                      \
                return QF_REJECT_TIME;                                                             \
            (st) = QF_RESET_GAP;                                                                   \
        } else if ((uint64_t)t_ - (uint64_t)t_prev_ > (g)->max_gap_u) {                            \
            /* the gap in unsigned arithmetic: t > t_prev, so no overflow */                       \
            (st) = QF_RESET_GAP;                                                                   \
        }                                                                                          \
    } while (0)

/* Admit one sample (in must not be NULL). On acceptance (QF_OK, QF_WARMUP,
 * QF_RESET_*) *q is unit and sign-aligned and *p the position to filter;
 * on rejection nothing is written and the guard is untouched. */
static inline qf_status qfi_guard_admit(qf_guard *g, const qf_sample *in, qf_quat *q, qf_vec3 *p)
{
    const uint32_t flags = in->flags;
    if (flags & QF_SAMPLE_LOST) return QF_REJECT_LOST;
    const float w = in->q.w, x = in->q.x, y = in->q.y, z = in->q.z;
    const float n2 = w * w + x * x + y * y + z * z;
    /* one range test covers NaN and Inf too: n2 is then NaN or Inf */
    if (!(n2 >= g->norm2_lo && n2 <= g->norm2_hi)) {
        /* classify only ever rejects; saying so here lets compilers and
         * analysers (clang-tidy) see that *q and *p are written whenever the
         * status accepts */
        const qf_status why = qfi_guard_classify(in->q, n2);
        return QFI_IS_REJECT(why) ? why : QF_REJECT_NONUNIT;
    }
    const int has_p = (flags & QF_SAMPLE_POSITION) != 0;
    /* the position range (guard.h): false for NaN too, and for +-Inf */
    if (has_p && !(fabsf(in->p.x) <= QF_POSITION_MAX && fabsf(in->p.y) <= QF_POSITION_MAX &&
                   fabsf(in->p.z) <= QF_POSITION_MAX))
        return QF_REJECT_NONFINITE;

    qf_status st = QF_WARMUP; /* the first sample after init/reset starts */
    float inv = 1.0f / sqrtf(n2);
    if (g->started) {
        QFI_GUARD_TIMELINE_OR_RETURN(g, in->t_ns, st);
        /* cos(angle/2) to the previous sample; negative: take -q, the
         * representative nearest the previous one (|q - q_prev|^2 > 2, §3.2) */
        const qf_quat r = g->q_prev;
        float c = (r.w * w + r.x * x + r.y * y + r.z * z) * inv;
        if (c < 0.0f) {
            inv = -inv;
            c = -c;
        }
        if (st == QF_OK && c < g->cos_half_jump) st = QF_RESET_JUMP;
    }
    const qf_quat u = qfi_quat(w * inv, x * inv, y * inv, z * inv);
    g->started = 1;
    g->run = 0;
    g->t_prev_ns = in->t_ns;
    g->q_prev = u;
    *q = u;
    if (st != QF_OK) g->has_position = 0;
    if (has_p) {
        g->has_position = 1;
        g->p_prev = in->p;
    }
    /* a sample without position repeats the last one, so position filters
     * run on every accepted sample once any position was seen */
    if (g->has_position)
        *p = g->p_prev;
    else
        *p = qfi_vec3(0.0f, 0.0f, 0.0f);
    return st;
}

#endif
