/* SPDX-License-Identifier: MIT */
/*
 * Internal: the scaffold of the families outside the FIR window (none, des,
 * kalman, oneeuro and their fixed-point builds), written once for both
 * number types: the guard type, its functions and the sample types are
 * parameters, and the family's own functions are called directly, so a
 * step compiles to what a hand-written one would (every core, -O2 and -Os).
 *
 * Init: QFI_FAMILY_INIT(f, s, valid, guard_init) is QF_ERR_NULL without an
 * instance, QF_ERR_PARAM for settings the family's plan rejects (valid == 0,
 * the rules of src/NAME_plan.h), else the status of guard_init
 * (qf_guard_init or qf_fx_guard_init) on the settings' guard part, and on
 * QF_OK the settings kept in f->settings. s is the settings or the
 * family's defaults, never NULL; valid is evaluated only for an instance.
 * QFI_FAMILY_INIT_GUARD is the same for a family that keeps no settings
 * struct of that type.
 *
 * Reset: QFI_FAMILY_RESET restarts the guard and holds the identity at the
 * origin, the output of every family before its first accepted sample;
 * QFI_FAMILY_RESET_STATES, the reset of a recursive family (des, kalman),
 * also starts its states there, the positions not started.
 *
 * Step of a recursive family: QFI_FAMILY_STEP is the whole body of the
 * family's step function: admit -> (reject: hold the previous output | start
 * or reset: restart on the sample, which is the output, warm-up length 1)
 * -> steady: the kernel, then the position half (no position: the sample's;
 * the first since the restart: the family starts its position states on
 * it; else its position update). The instance f has members guard, last
 * and pos_started; the family supplies
 *     restart(f, &q)           its states for a (re)start on q, the
 *                              positions not started;
 *     restart_position(f, p)   its position states for a start on p (sets
 *                              pos_started);
 *     kernel(f, &q, scratch)   a steady sample q: sets f->last.q; scratch
 *                              carries what the position half of the same
 *                              step needs (the float Kalman gain);
 *     position(f, p, scratch)  a steady position p: sets f->last.p.
 * (The kernel writes the output in place: a copy through a local costs
 * a few instructions a step on Cortex-M.)
 */
#ifndef QFILTER_FAMILY_H
#define QFILTER_FAMILY_H

#include <stddef.h>
#include <string.h>

#include "qfilter/types.h"

/* Float positions run in four lanes (x, y, z, 0) where that is one SIMD
 * register (lane4.h); elsewhere the fourth (input 0, its states stay 0 for
 * ever) is left out. */
#define QFI_POSITION_LANES (QFI_LANE4_SIMD ? 4 : 3)

/* A float output whose squared norm is below (1e-6)^2 is degenerate: the
 * family emits its input instead (docs/filters.md). */
#define QFI_MIN_NORM2 1e-12f

/* What a steady kernel hands to the position half of its step. */
typedef struct qfi_family_scratch {
    float k[3];
} qfi_family_scratch;

static inline qf_status qfi_family_keep(qf_status guard, void *kept, const void *s, size_t size)
{
    if (guard == QF_OK) memcpy(kept, s, size);
    return guard;
}

#define QFI_FAMILY_INIT_GUARD(f, s, valid, guard_init)                                             \
    (!(f) ? QF_ERR_NULL : !(valid) ? QF_ERR_PARAM : guard_init(&(f)->guard, &(s)->guard))

#define QFI_FAMILY_INIT(f, s, valid, guard_init)                                                   \
    (!(f)       ? QF_ERR_NULL                                                                      \
     : !(valid) ? QF_ERR_PARAM                                                                     \
                : qfi_family_keep(guard_init(&(f)->guard, &(s)->guard), &(f)->settings, (s),       \
                                  sizeof *(s)))

#define QFI_FAMILY_RESET(f, guard_reset, identity, origin)                                         \
    do {                                                                                           \
        guard_reset(&(f)->guard);                                                                  \
        (f)->last.q = (identity);                                                                  \
        (f)->last.p = (origin);                                                                    \
    } while (0)

#define QFI_FAMILY_RESET_STATES(f, guard_reset, identity, origin, restart, restart_position)       \
    do {                                                                                           \
        QFI_FAMILY_RESET(f, guard_reset, identity, origin);                                        \
        restart_position((f), (f)->last.p);                                                        \
        restart((f), &(f)->last.q);                                                                \
    } while (0)

#define QFI_FAMILY_STEP(f, in, out, admit, quat_t, pos_t, restart, restart_position, kernel,       \
                        position)                                                                  \
    do {                                                                                           \
        if (!(f) || !(in) || !(out)) return QF_ERR_NULL;                                           \
        quat_t q_;                                                                                 \
        pos_t p_;                                                                                  \
        const qf_status st_ = admit(&(f)->guard, (in), &q_, &p_);                                  \
        if (st_ > QF_RESET_GAP) { /* QF_REJECT_* or QF_ERR_* (stable values, types.h) */           \
            *(out) = (f)->last;                                                                    \
            return st_;                                                                            \
        }                                                                                          \
        if (st_ != QF_OK) { /* start or reset: the sample is the output */                         \
            restart((f), &q_);                                                                     \
            if ((f)->guard.has_position) restart_position((f), p_);                                \
            (f)->last.q = q_;                                                                      \
            (f)->last.p = p_;                                                                      \
            *(out) = (f)->last;                                                                    \
            return st_ == QF_WARMUP ? QF_OK : st_; /* warm-up length 1 */                          \
        }                                                                                          \
        qfi_family_scratch scratch_;                                                               \
        kernel((f), &q_, &scratch_);                                                               \
        if (!(f)->guard.has_position) {                                                            \
            (f)->last.p = p_;                                                                      \
        } else if (!(f)->pos_started) { /* first position since the (re)start */                   \
            restart_position((f), p_);                                                             \
            (f)->last.p = p_;                                                                      \
        } else {                                                                                   \
            position((f), p_, &scratch_);                                                          \
        }                                                                                          \
        *(out) = (f)->last;                                                                        \
        return QF_OK;                                                                              \
    } while (0)

#endif
