/* SPDX-License-Identifier: MIT */
/*
 * Internal: the scaffold of the adaptive family's step, written once for
 * both number types (src/adaptive.c, src/fx_adaptive.c): admit -> (reject:
 * hold | start or reset: restart) -> the kernel -> the warm-up count. The
 * kernels stay in their own files; what they share is the control, which
 * does not depend on the number type.
 *
 * A template for the two files: the float one includes it as it is, the
 * fixed-point one defines QFI_ADAPTIVE_FIXED_POINT first; it names the
 * types qfi_ad_self (the instance), qfi_ad_quat, qfi_ad_pos, qfi_ad_pose
 * and its guard's admission (QFI_AD_GUARD_ADMIT) for that number type and declares the two
 * functions of the family's own history, which each file defines: restart_orientation(f, q)   the
 * first sample held still; head 0, count 1; restart_position(f, p)      the same for positions;
 * position_started 1. The instance has the fields guard (with has_position), window, count,
 * position_started and last. Every function here is static inline and
 * called once per file, so the step's code is the one written out.
 */
#ifndef QFILTER_ADAPTIVE_SCAFFOLD_H
#define QFILTER_ADAPTIVE_SCAFFOLD_H

#include "guard_inline.h"

#ifdef QFI_ADAPTIVE_FIXED_POINT
#include "qfilter/fx_adaptive.h"
typedef qf_fx_adaptive qfi_ad_self;
typedef qf_fx_quat qfi_ad_quat;
typedef qf_fx_pos qfi_ad_pos;
typedef qf_fx_pose qfi_ad_pose;
#define QFI_AD_GUARD_ADMIT qf_fx_guard_admit
#else
#include "qfilter/adaptive.h"
typedef qf_adaptive qfi_ad_self;
typedef qf_quat qfi_ad_quat;
typedef qf_vec3 qfi_ad_pos;
typedef qf_pose qfi_ad_pose;
#define QFI_AD_GUARD_ADMIT qfi_guard_admit /* inlined */
#endif

static void restart_orientation(qfi_ad_self *f, qfi_ad_quat q);
static void restart_position(qfi_ad_self *f, qfi_ad_pos p);

/* The guard said st != QF_OK: a rejection repeats the previous output and
 * touches nothing; a start or reset restarts the history on (q, p), every
 * virtual neighbour equal to the sample, so all offsets are zero and the
 * output is the sample itself. Returns st. */
static inline qf_status qfi_adaptive_hold_or_restart(qfi_ad_self *f, qf_status st,
                                                     const qfi_ad_quat *q, const qfi_ad_pos *p,
                                                     qfi_ad_pose *out)
{
    if (st > QF_RESET_GAP) { /* rejected: state untouched */
        *out = f->last;
        return st;
    }
    restart_orientation(f, *q);
    f->position_started = 0;
    if (f->guard.has_position) restart_position(f, *p);
    f->last.q = *q;
    f->last.p = *p;
    *out = f->last;
    return st;
}

/* The head of a step (f, in, out: the step's arguments; q, p: pointers to
 * the admitted sample): NULL pointers return QF_ERR_NULL, a rejection or a
 * start or reset returns its status (qfi_adaptive_hold_or_restart), both
 * from the step; after it, (*q, *p) is a steady sample for the kernel. A
 * macro: the step keeps the code it had written out (an inline function
 * doing the same cost +2.2 % on callgrind's incremental row, ir.sh 10). */
#define QFI_ADAPTIVE_ADMIT_OR_RETURN(f, in, q, p, out)                                             \
    do {                                                                                           \
        if (!(f) || !(in) || !(out)) return QF_ERR_NULL;                                           \
        const qf_status st_ = QFI_AD_GUARD_ADMIT(&(f)->guard, (in), (q), (p));                     \
        if (st_ != QF_OK) return qfi_adaptive_hold_or_restart((f), st_, (q), (p), (out));          \
    } while (0)

/* The end of a steady step, f->last written: the warm-up count (W = n + 1
 * samples, w = f->window) and the status. */
static inline qf_status qfi_adaptive_finish(qfi_ad_self *f, int w, qfi_ad_pose *out)
{
    if (f->count < w) f->count++;
    *out = f->last;
    return f->count < w ? QF_WARMUP : QF_OK;
}

/* As after init, the guard reset by the caller: the identity held, the
 * positions at the origin, no sample counted. */
static inline void qfi_adaptive_reset_history(qfi_ad_self *f, qfi_ad_quat identity, qfi_ad_pos zero)
{
    restart_orientation(f, identity);
    restart_position(f, zero);
    f->position_started = 0;
    f->count = 0;
    f->last.q = identity;
    f->last.p = zero;
}

#endif
