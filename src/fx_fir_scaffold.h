/* SPDX-License-Identifier: MIT */
/*
 * Internal: the fixed-point FIR scaffold, written once for fx_spfir and
 * fx_epfir; the same steps as the float one (fir_scaffold.h). Unlike the
 * float spfir the fixed-point families fill their rings on a restart (their
 * sums read every slot), so a ring is never longer than ring_taps.
 */
#ifndef QFILTER_FX_FIR_SCAFFOLD_H
#define QFILTER_FX_FIR_SCAFFOLD_H

#include "qfilter/fx_fir.h"
#include "qfilter/fx_spfir.h"
#include "fx_inline.h"

/* The kernel a (and the mask b, unless NULL) in fixed point, the guard and
 * the window lengths. */
static inline qf_status qfi_fx_fir_init(qf_fx_fir_state *w, const qf_fir_settings *s, int32_t *a,
                                        int32_t *b)
{
    int past = 0, future = 0;
    qf_status st = qfi_fx_fir_kernel(s, a, b, &past, &future);
    if (st != QF_OK) return st;
    st = qf_fx_guard_init(&w->guard, &s->guard);
    if (st != QF_OK) return st;
    w->past = past;
    w->future = future;
    w->n = past + future + 1;
    w->taps16 = qfi_fx_taps16(a, w->n);
    return QF_OK;
}

/* The window length; QF_MAX_TAPS for an instance not initialised (a reset
 * before init must not write outside the rings). */
static inline int qfi_fx_fir_ring_taps(const qf_fx_fir_state *w)
{
    return w->n >= 1 && w->n <= QF_MAX_TAPS ? w->n : QF_MAX_TAPS;
}

static inline void qfi_fx_fir_fill_positions(const qf_fx_fir_state *w, qf_fx_pos *ring, qf_fx_pos p)
{
    for (int k = 0; k < 2 * qfi_fx_fir_ring_taps(w); k++)
        ring[k] = p;
}

/* As after init; the family resets its orientation ring itself. */
static inline void qfi_fx_fir_reset(qf_fx_fir_state *w, qf_fx_pos *p_ring)
{
    qf_fx_guard_reset(&w->guard);
    qfi_fx_fir_fill_positions(w, p_ring, qfi_fx_pos(0, 0, 0));
    w->head = 0;
    w->position_started = 0;
    w->count = 0;
    w->last.q = QF_FX_QUAT_IDENTITY;
    w->last.p = qfi_fx_pos(0, 0, 0);
}

/* The guard's verdict; a rejected sample repeats the previous output. */
static inline qf_status qfi_fx_fir_admit(qf_fx_fir_state *w, const qf_fx_sample *in, qf_fx_quat *q,
                                         qf_fx_pos *p, qf_fx_pose *out)
{
    const qf_status st = qf_fx_guard_admit(&w->guard, in, q, p);
    if (st > QF_RESET_GAP) *out = w->last;
    return st;
}

/* A start or reset, once the family has refilled its orientation ring. */
static inline qf_status qfi_fx_fir_restart(qf_fx_fir_state *w, qf_fx_pos *p_ring, qf_fx_quat q,
                                           qf_fx_pos p, qf_status st, qf_fx_pose *out)
{
    w->head = 0;
    w->count = 1;
    w->position_started = 0;
    if (w->guard.has_position) {
        qfi_fx_fir_fill_positions(w, p_ring, p);
        w->position_started = 1;
    }
    w->last.q = q;
    w->last.p = p;
    *out = w->last;
    return st == QF_WARMUP && w->n == 1 ? QF_OK : st;
}

static inline int qfi_fx_fir_advance(qf_fx_fir_state *w)
{
    const int h = w->head + 1 == w->n ? 0 : w->head + 1;
    w->head = h;
    return h;
}

/* The position half of a steady step (kernel a, positions are linear), the
 * warm-up count and the status; w->last.q is the kernel's output. */
static inline qf_status qfi_fx_fir_finish(qf_fx_fir_state *w, qf_fx_pos *p_ring, const int32_t *a,
                                          int h, qf_fx_pos p, qf_fx_pose *out)
{
    const int n = w->n;
    if (w->guard.has_position) {
        if (!w->position_started) {
            qfi_fx_fir_fill_positions(w, p_ring, p);
            w->position_started = 1;
        }
        p_ring[h] = p_ring[h + n] = p;
        w->last.p = qfi_fx_pos_tap_sum(a, &p_ring[h + 1], n, w->taps16);
    } else {
        w->last.p = p;
    }
    if (w->count < n) w->count++;
    *out = w->last;
    return w->count < n ? QF_WARMUP : QF_OK;
}

/* The family's public reset, step and set over the scaffold, written once:
 * reset = the scaffold's, then the family's restart_orientation on the
 * identity; step = admit → hold (rejected) or restart (start, jump, gap) →
 * the family's kernel on a steady sample; set = qf_fir_set. The family file defines, before
 * this, `static void restart_orientation(qf_fx_<family> *, qf_fx_quat)` and
 * `static qf_status kernel(qf_fx_<family> *, const qf_fx_quat *, const
 * qf_fx_pos *, qf_fx_pose *)` (which ends in qfi_fx_fir_finish); both are static and
 * called once, so the compiler inlines them as it did when each step was
 * written out (the instruction counts of make profile are unchanged). */
#define QFI_FX_FIR_FAMILY_FUNCTIONS(family)                                                        \
    void qf_fx_##family##_reset(qf_fx_##family *f)                                                 \
    {                                                                                              \
        if (!f) return;                                                                            \
        qfi_fx_fir_reset(&f->fir, f->p);                                                           \
        restart_orientation(f, QF_FX_QUAT_IDENTITY);                                               \
    }                                                                                              \
                                                                                                   \
    qf_status qf_fx_##family##_step(qf_fx_##family *f, const qf_fx_sample *in, qf_fx_pose *out)    \
    {                                                                                              \
        if (!f || !in || !out) return QF_ERR_NULL;                                                 \
        qf_fx_quat q;                                                                              \
        qf_fx_pos p;                                                                               \
        const qf_status st = qfi_fx_fir_admit(&f->fir, in, &q, &p, out);                           \
        if (st != QF_OK) {                                                                         \
            if (st > QF_RESET_GAP) return st;                                                      \
            restart_orientation(f, q);                                                             \
            return qfi_fx_fir_restart(&f->fir, f->p, q, p, st, out);                               \
        }                                                                                          \
        return kernel(f, &q, &p, out);                                                             \
    }                                                                                              \
                                                                                                   \
    qf_status qf_fx_##family##_set(qf_fx_##family##_settings *s, const char *key,                  \
                                   const char *value)                                              \
    {                                                                                              \
        return qf_fir_set(s, key, value);                                                          \
    }

#endif
