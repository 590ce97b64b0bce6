/* SPDX-License-Identifier: MIT */
/*
 * Internal: the float FIR scaffold, written once for spfir and epfir. A
 * step is admit -> (reject: hold | start or reset: restart) -> steady; the
 * scaffold does all of it but the family's kernel, which sees only steady
 * samples. Positions are linear in both families, so their half of the
 * window (fir_positions.h: the kernel a over a ring of positions) is the
 * scaffold's too.
 *
 * A family supplies two functions of its own state and the scaffold runs
 * the step (qfi_fir_step, inlined: the calls through the two pointers are
 * direct calls the compiler inlines):
 *     restart(f, q)    its virtual history for a (re)start on q;
 *     kernel(f, q)     a steady sample q: advance the ring (qfi_fir_advance),
 *                      set f->fir.last.q, return the new head.
 */
#ifndef QFILTER_FIR_SCAFFOLD_H
#define QFILTER_FIR_SCAFFOLD_H

#include "qfilter/fir.h"
#include "qfilter/kernel.h"
#include "guard_inline.h"
#include "fir_positions.h"
#include "lane4.h"

/* Validate the settings and lay out the window: a[0..n-1] the normalised
 * kernel (zero beyond), a4 the same in every lane, the guard initialised. */
static inline qf_status qfi_fir_init(qf_fir_state *w, const qf_fir_settings *s, float *a,
                                     qf_lane4 *a4)
{
    float k[QF_MAX_TAPS];
    int past = 0, future = 0;
    qf_status st = qf_kernel_window(s->kernel, s->length, s->future, k, &past, &future);
    if (st != QF_OK) return st;
    st = qf_guard_init(&w->guard, &s->guard);
    if (st != QF_OK) return st;
    w->past = past;
    w->future = future;
    w->n = past + future + 1;
    for (int i = 0; i < QF_MAX_TAPS; i++) {
        a[i] = i < w->n ? k[i] : 0.0f;
        a4[i] = qfi_lane4(a[i], a[i], a[i], a[i]);
    }
    return QF_OK;
}

/* As after init: no history, the identity held, positions at the origin.
 * The family resets its orientation history itself. */
static inline void qfi_fir_reset(qf_fir_state *w, qf_lane4 *p_ring)
{
    qf_guard_reset(&w->guard);
    w->head = 0;
    w->count = 0;
    qfi_fir_positions_fill(p_ring, w->n, qfi_vec3(0.0f, 0.0f, 0.0f));
    w->position_started = 0;
    w->p_sum = qfi_lane4(0.0f, 0.0f, 0.0f, 0.0f);
    w->last.q = QF_QUAT_IDENTITY;
    w->last.p = qfi_vec3(0.0f, 0.0f, 0.0f);
}

/* The guard's verdict on *in, the sample as admitted in *s; a rejected
 * sample leaves every state untouched and repeats the previous output. */
static inline qf_status qfi_fir_admit(qf_fir_state *w, const qf_sample *in, qf_sample *s,
                                      qf_pose *out)
{
    const qf_status st = qfi_guard_admit(&w->guard, in, &s->q, &s->p);
    if (st > QF_RESET_GAP) *out = w->last;
    return st;
}

/* A start or reset on s, once the family has restarted its orientation
 * history: the output is the sample itself, since every virtual neighbour
 * equals it (§3.2 warm-up: the first sample held still). */
static inline qf_status qfi_fir_restart(qf_fir_state *w, qf_lane4 *p_ring, const qf_sample *s,
                                        qf_status st, qf_pose *out)
{
    w->head = 0;
    w->count = 1;
    w->position_started = 0;
    if (w->guard.has_position) {
        qfi_fir_positions_fill(p_ring, w->n, s->p);
        w->position_started = 1;
    }
    w->last.q = s->q;
    w->last.p = s->p;
    *out = w->last;
    return st == QF_WARMUP && w->n == 1 ? QF_OK : st;
}

typedef void (*qfi_fir_restart_fn)(void *f, qf_quat q);
typedef int (*qfi_fir_kernel_fn)(void *f, qf_quat q);

/* The slot the new sample goes to: the head, one on. */
static inline int qfi_fir_advance(qf_fir_state *w)
{
    const int h = w->head + 1 == w->n ? 0 : w->head + 1;
    w->head = h;
    return h;
}

/* The position half of a steady step, the warm-up count and the status;
 * f->fir.last.q is the kernel's output. */
static inline qf_status qfi_fir_finish(qf_fir_state *w, qf_lane4 *p_ring, const qf_lane4 *a4, int h,
                                       qf_vec3 p, qf_pose *out)
{
    const int n = w->n;
    if (w->guard.has_position) {
        w->p_sum = qfi_fir_positions_step(p_ring, a4, n, h, &w->position_started, p);
        w->last.p = qfi_vec3_lane4(w->p_sum);
    } else {
        w->last.p = p;
    }
    if (w->count < n) w->count++;
    *out = w->last;
    return w->count < n ? QF_WARMUP : QF_OK;
}

/* One step: admit; rejected: hold the previous output; start or reset:
 * restart; steady: the family's kernel, then the position half. */
static inline qf_status qfi_fir_step(void *f, qf_fir_state *w, qf_lane4 *p_ring, const qf_lane4 *a4,
                                     const qf_sample *in, qf_pose *out, qfi_fir_restart_fn restart,
                                     qfi_fir_kernel_fn kernel)
{
    if (!in || !out) return QF_ERR_NULL;
    qf_sample s;
    const qf_status st = qfi_fir_admit(w, in, &s, out);
    if (st != QF_OK) {
        if (st > QF_RESET_GAP) return st;
        restart(f, s.q);
        return qfi_fir_restart(w, p_ring, &s, st, out);
    }
    const int h = kernel(f, s.q);
    return qfi_fir_finish(w, p_ring, a4, h, s.p, out);
}

/* The family's public reset, step and set over the scaffold, written once
 * for every float FIR family: reset = the scaffold's, then the family's
 * restart_orientation on the identity; step = qfi_fir_step with the
 * family's restart_orientation and kernel (both static, defined before
 * this in the family's file); set = qf_fir_set (one settings struct). */
#define QFI_FIR_FAMILY_FUNCTIONS(family)                                                           \
    void qf_##family##_reset(qf_##family *f)                                                       \
    {                                                                                              \
        if (!f) return;                                                                            \
        qfi_fir_reset(&f->fir, f->p);                                                              \
        restart_orientation(f, QF_QUAT_IDENTITY);                                                  \
    }                                                                                              \
                                                                                                   \
    qf_status qf_##family##_step(qf_##family *f, const qf_sample *in, qf_pose *out)                \
    {                                                                                              \
        if (!f) return QF_ERR_NULL;                                                                \
        return qfi_fir_step(f, &f->fir, f->p, f->a4, in, out, restart_orientation, kernel);        \
    }                                                                                              \
                                                                                                   \
    qf_status qf_##family##_set(qf_##family##_settings *s, const char *key, const char *value)     \
    {                                                                                              \
        return qf_fir_set(s, key, value);                                                          \
    }

#endif
