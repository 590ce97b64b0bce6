/* SPDX-License-Identifier: MIT */
#include "qfilter/fx_epfir.h"

#include <stddef.h>

#include "qfilter/fx_spfir.h"
#include "fx_fir_scaffold.h"
#include "fx_inline.h"

const qf_fx_epfir_settings qf_fx_epfir_defaults = QF_FIR_DEFAULTS_INIT;

qf_status qf_fx_epfir_init(qf_fx_epfir *f, const qf_fx_epfir_settings *settings)
{
    if (!f) return QF_ERR_NULL;
    const qf_status st =
        qfi_fx_fir_init(&f->fir, settings ? settings : &qf_fx_epfir_defaults, f->a, NULL);
    if (st != QF_OK) return st;
    qf_fx_epfir_reset(f);
    return QF_OK;
}

/* the first sample held still (§3.2 warm-up) */
static void restart_orientation(qf_fx_epfir *f, qf_fx_quat q)
{
    for (int k = 0; k < 2 * qfi_fx_fir_ring_taps(&f->fir); k++)
        f->q[k] = q;
}

/* a steady sample q (position p) */
static qf_status kernel(qf_fx_epfir *f, const qf_fx_quat *q, const qf_fx_pos *p, qf_fx_pose *out)
{
    const int n = f->fir.n;
    const int h = qfi_fx_fir_advance(&f->fir);
    f->q[h] = f->q[h + n] = *q;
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
    if (!qfi_fx_normalise64(s, &f->fir.last.q)) f->fir.last.q = w[f->fir.past]; /* degenerate */
    return qfi_fx_fir_finish(&f->fir, f->p, f->a, h, *p, out);
}

QFI_FX_FIR_FAMILY_FUNCTIONS(epfir)
