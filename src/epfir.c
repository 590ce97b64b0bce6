/* SPDX-License-Identifier: MIT */
#include "qfilter/epfir.h"

#include "qfilter/kernel.h"
#include "guard_inline.h"
#include "fir_positions.h"
#include "lane4.h"

const qf_epfir_settings qf_epfir_defaults = {
    5, -1, {1.0f / 16, 4.0f / 16, 6.0f / 16, 4.0f / 16, 1.0f / 16}, QF_GUARD_DEFAULTS_INIT};

qf_status qf_epfir_init(qf_epfir *f, const qf_epfir_settings *settings)
{
    if (!f) return QF_ERR_NULL;
    const qf_epfir_settings *s = settings ? settings : &qf_epfir_defaults;
    float a[QF_MAX_TAPS];
    int past = 0, future = 0;
    qf_status st = qf_kernel_window(s->kernel, s->length, s->future, a, &past, &future);
    if (st != QF_OK) return st;
    st = qf_guard_init(&f->guard, &s->guard);
    if (st != QF_OK) return st;
    f->past = past;
    f->future = future;
    f->n = past + future + 1;
    for (int k = 0; k < QF_MAX_TAPS; k++) {
        f->a[k] = k < f->n ? a[k] : 0.0f;
        f->a4[k] = qfi_lane4(f->a[k], f->a[k], f->a[k], f->a[k]);
    }
    qf_epfir_reset(f);
    return QF_OK;
}

/* Virtual history for a (re)start: the first sample held still. The
 * virtual samples weigh in the kernel sum like real ones, so the ring in
 * use is filled, and only it: 2n entries, not the capacity. */
static void restart_orientation(qf_epfir *f, qf_quat q)
{
    for (int k = 0; k < 2 * f->n; k++)
        f->q[k] = qfi_lane4_quat(q);
    f->head = 0;
    f->count = 1;
    f->position_started = 0;
}

void qf_epfir_reset(qf_epfir *f)
{
    if (!f) return;
    qf_guard_reset(&f->guard);
    restart_orientation(f, QF_QUAT_IDENTITY);
    qfi_fir_positions_fill(f->p, f->n, qfi_vec3(0.0f, 0.0f, 0.0f));
    f->position_started = 0;
    f->count = 0;
    f->last.q = QF_QUAT_IDENTITY;
    f->last.p = qfi_vec3(0.0f, 0.0f, 0.0f);
}

qf_status qf_epfir_step(qf_epfir *f, const qf_sample *in, qf_pose *out)
{
    if (!f || !in || !out) return QF_ERR_NULL;
    qf_sample s;
    qf_status st = qfi_guard_admit(&f->guard, in, &s.q, &s.p);
    if (st != QF_OK) {
        if (st > QF_RESET_GAP) { /* rejected: state untouched */
            *out = f->last;
            return st;
        }
        /* start or reset: every virtual neighbour equals the sample */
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
    int h = f->head + 1 == n ? 0 : f->head + 1;
    f->head = h;
    /* s.q is sign-aligned with its predecessor by the guard (§3.2), so the
     * window lies in one hemisphere for motion below 90 degrees a step */
    f->q[h] = f->q[h + n] = qfi_lane4_quat(s.q);
    qf_quat sum = qfi_quat_lane4(qfi_lane4_weighted_sum(f->a4, &f->q[h + 1], n));
    float norm2 = qfi_dot(sum, sum);
    /* renormalisation (§3.3); a near-zero sum has no direction */
    f->last.q = norm2 >= 1e-12f ? qfi_scale(sum, 1.0f / sqrtf(norm2))
                                : qfi_quat_lane4(f->q[h + 1 + f->past]);
    if (f->guard.has_position) {
        f->last.p =
            qfi_vec3_lane4(qfi_fir_positions_step(f->p, f->a4, n, h, &f->position_started, s.p));
    } else {
        f->last.p = s.p;
    }
    if (f->count < n) f->count++;
    *out = f->last;
    return f->count < n ? QF_WARMUP : QF_OK;
}

qf_status qf_epfir_set(qf_epfir_settings *s, const char *key, const char *value)
{
    if (!s) return QF_ERR_NULL;
    return qf_kernel_set(s->kernel, &s->length, &s->future, key, value);
}
