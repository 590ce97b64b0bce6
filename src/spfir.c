/* SPDX-License-Identifier: MIT */
#include "qfilter/spfir.h"

#include "qfilter/kernel.h"
#include "guard_inline.h"
#include "fir_positions.h"
#include "lane4.h"
#include "quat_fast.h"

const qf_spfir_settings qf_spfir_defaults = {
    5, -1, {1.0f / 16, 4.0f / 16, 6.0f / 16, 4.0f / 16, 1.0f / 16}, QF_GUARD_DEFAULTS_INIT};

qf_status qf_spfir_init(qf_spfir *f, const qf_spfir_settings *settings)
{
    if (!f) return QF_ERR_NULL;
    const qf_spfir_settings *s = settings ? settings : &qf_spfir_defaults;
    float a[QF_MAX_TAPS];
    int past = 0, future = 0;
    qf_status st = qf_kernel_window(s->kernel, s->length, s->future, a, &past, &future);
    if (st != QF_OK) return st;
    st = qf_guard_init(&f->guard, &s->guard);
    if (st != QF_OK) return st;
    f->past = past;
    f->future = future;
    f->n = past + future + 1;
    for (int k = 0; k < QF_MAX_TAPS; k++)
        f->a[k] = f->b[k] = 0.0f;
    for (int k = 0; k < f->n; k++)
        f->a[k] = a[k];
    st = qf_kernel_offset_mask(f->a, past, future, f->b);
    if (st != QF_OK) return st;
    for (int k = 0; k < QF_MAX_TAPS; k++) {
        f->a4[k] = qfi_lane4(f->a[k], f->a[k], f->a[k], f->a[k]);
        f->b4[k] = qfi_lane4(f->b[k], f->b[k], f->b[k], f->b[k]);
    }
    qf_spfir_reset(f);
    return QF_OK;
}

/* Virtual history for a (re)start on q (§3.2 warm-up, docs/filters.md):
 * the first sample held still, i.e. every displacement zero. Nothing is
 * filled: the step reads only entries written since the restart (count of
 * them) and takes the virtual ones as zero displacements and q_start, so a
 * restart costs a few stores whatever the kernel length. */
static void restart_orientation(qf_spfir *f, qf_quat q)
{
    f->q[0] = f->q[f->n] = q; /* both copies of slot 0 (the head) */
    f->q_start = q;
    f->head = 0;
    f->count = 1;
    f->position_started = 0;
}

void qf_spfir_reset(qf_spfir *f)
{
    if (!f) return;
    qf_guard_reset(&f->guard);
    restart_orientation(f, QF_QUAT_IDENTITY);
    qfi_fir_positions_fill(f->p, f->n, qfi_vec3(0.0f, 0.0f, 0.0f));
    f->position_started = 0;
    f->count = 0;
    f->gain = f->p_sum = qfi_lane4(0.0f, 0.0f, 0.0f, 0.0f);
    f->last.q = QF_QUAT_IDENTITY;
    f->last.p = qfi_vec3(0.0f, 0.0f, 0.0f);
}

qf_status qf_spfir_step(qf_spfir *f, const qf_sample *in, qf_pose *out)
{
    if (!f || !in || !out) return QF_ERR_NULL;
    qf_sample s;
    qf_status st = qfi_guard_admit(&f->guard, in, &s.q, &s.p);
    if (st != QF_OK) {
        if (st > QF_RESET_GAP) { /* rejected: state untouched */
            *out = f->last;
            return st;
        }
        /* start or reset: the output is the sample itself, since every
         * virtual neighbour equals it (eq. 3.12 with all omega = 0) */
        restart_orientation(f, s.q);
        if (f->guard.has_position) {
            qfi_fir_positions_fill(f->p, f->n, s.p);
            f->position_started = 1;
        }
        f->last.q = s.q;
        f->last.p = s.p;
        *out = f->last;
        return st == QF_WARMUP && f->n == 1 ? QF_OK : st;
    }
    const int n = f->n;
    int h = f->head;
    /* newest displacement omega = log(q_{i-1}^-1 q_i) (eq. 3.3); the guard
     * sign-aligned q_i, so this is the short arc */
    qf_lane4 w = qfi_lane4_vec3(qfi_log_small(qfi_between(f->q[h], s.q)));
    h = h + 1 == n ? 0 : h + 1;
    f->head = h;
    f->omega[h] = f->omega[h + n] = w;
    f->q[h] = f->q[h + n] = s.q;
    /* gain on the centre sample, eq. 3.12: the window [h+1, h+n] holds
     * omega_{i-n} .. omega_{i-1}; the mask b_{-L..R-1} covers the last n-1.
     * Of those, the newest `written` were computed since the restart; the
     * older ones are the virtual zeros, and since the sum runs oldest first,
     * leaving out its leading zero terms gives the same float result. */
    const int written = f->count < n - 1 ? f->count : n - 1;
    const int skip = n - 1 - written;
    f->gain = qfi_lane4_weighted_sum_vec(&f->b4[skip], &f->omega[h + 2 + skip], written);
    /* the centre is virtual (the first sample) until count + 1 samples
     * reach back to it */
    const qf_quat centre = f->past + f->count + 1 >= n ? f->q[h + 1 + f->past] : f->q_start;
    f->last.q = qfi_mul(centre, qfi_exp_small(qfi_vec3_lane4(f->gain)));
    if (f->guard.has_position) {
        f->p_sum = qfi_fir_positions_step(f->p, f->a4, n, h, &f->position_started, s.p);
        f->last.p = qfi_vec3_lane4(f->p_sum);
    } else {
        f->last.p = s.p;
    }
    if (f->count < n) f->count++;
    *out = f->last;
    return f->count < n ? QF_WARMUP : QF_OK;
}

qf_status qf_spfir_set(qf_spfir_settings *s, const char *key, const char *value)
{
    if (!s) return QF_ERR_NULL;
    return qf_kernel_set(s->kernel, &s->length, &s->future, key, value);
}
