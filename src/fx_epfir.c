/* SPDX-License-Identifier: MIT */
#include "qfilter/fx_epfir.h"

#include <stddef.h>

#include "qfilter/fx_spfir.h"
#include "fx_inline.h"

const qf_fx_epfir_settings qf_fx_epfir_defaults = QF_FIR_DEFAULTS_INIT;

qf_status qf_fx_epfir_init(qf_fx_epfir *f, const qf_fx_epfir_settings *settings)
{
    if (!f) return QF_ERR_NULL;
    const qf_fx_epfir_settings *s = settings ? settings : &qf_fx_epfir_defaults;
    int past = 0, future = 0;
    qf_status st = qfi_fx_fir_kernel(s, f->a, NULL, &past, &future);
    if (st != QF_OK) return st;
    st = qf_fx_guard_init(&f->guard, &s->guard);
    if (st != QF_OK) return st;
    f->past = past;
    f->future = future;
    f->n = past + future + 1;
    f->taps16 = qfi_fx_taps16(f->a, f->n);
    qf_fx_epfir_reset(f);
    return QF_OK;
}

/* the window length; QF_MAX_TAPS for an instance not initialised (a reset
 * before init must not write outside the rings) */
static int ring_taps(const qf_fx_epfir *f)
{
    return f->n >= 1 && f->n <= QF_MAX_TAPS ? f->n : QF_MAX_TAPS;
}

static void restart_orientation(qf_fx_epfir *f, qf_fx_quat q)
{
    for (int k = 0; k < 2 * ring_taps(f); k++)
        f->q[k] = q;
    f->head = 0;
    f->count = 1;
    f->position_started = 0;
}

static void restart_position(qf_fx_epfir *f, qf_fx_pos p)
{
    for (int k = 0; k < 2 * ring_taps(f); k++)
        f->p[k] = p;
    f->position_started = 1;
}

void qf_fx_epfir_reset(qf_fx_epfir *f)
{
    if (!f) return;
    qf_fx_guard_reset(&f->guard);
    restart_orientation(f, QF_FX_QUAT_IDENTITY);
    restart_position(f, qfi_fx_pos(0, 0, 0));
    f->position_started = 0;
    f->count = 0;
    f->last.q = QF_FX_QUAT_IDENTITY;
    f->last.p = qfi_fx_pos(0, 0, 0);
}

qf_status qf_fx_epfir_step(qf_fx_epfir *f, const qf_fx_sample *in, qf_fx_pose *out)
{
    if (!f || !in || !out) return QF_ERR_NULL;
    qf_fx_quat q;
    qf_fx_pos p;
    qf_status st = qf_fx_guard_admit(&f->guard, in, &q, &p);
    if (st != QF_OK) {
        if (st > QF_RESET_GAP) {
            *out = f->last;
            return st;
        }
        restart_orientation(f, q);
        if (f->guard.has_position) restart_position(f, p);
        f->last.q = q;
        f->last.p = p;
        *out = f->last;
        return st == QF_WARMUP && f->n == 1 ? QF_OK : st;
    }
    const int n = f->n;
    int h = f->head;
    h = h + 1 == n ? 0 : h + 1;
    f->head = h;
    f->q[h] = f->q[h + n] = q;
    /* sum a_m q_{c+m}: each |a_m q| < 2^61 and sum |a_m| <= 3.99 */
    int64_t s[4] = {0, 0, 0, 0};
    const qf_fx_quat *w = &f->q[h + 1];
    for (int k = 0; k < n; k++) {
        s[0] += qfi_fx_mul64(f->a[k], w[k].w);
        s[1] += qfi_fx_mul64(f->a[k], w[k].x);
        s[2] += qfi_fx_mul64(f->a[k], w[k].y);
        s[3] += qfi_fx_mul64(f->a[k], w[k].z);
    }
    for (int c = 0; c < 4; c++)
        s[c] >>= 30;
    if (!qfi_fx_normalise64(s, &f->last.q)) f->last.q = w[f->past]; /* degenerate: centre */
    if (f->guard.has_position) {
        if (!f->position_started) restart_position(f, p);
        f->p[h] = f->p[h + n] = p;
        f->last.p = qfi_fx_pos_tap_sum(f->a, &f->p[h + 1], n, f->taps16);
    } else {
        f->last.p = p;
    }
    if (f->count < n) f->count++;
    *out = f->last;
    return f->count < n ? QF_WARMUP : QF_OK;
}

qf_status qf_fx_epfir_set(qf_fx_epfir_settings *s, const char *key, const char *value)
{
    return qf_epfir_set(s, key, value);
}
