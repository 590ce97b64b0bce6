/* SPDX-License-Identifier: MIT */
#include "qfilter/epfir.h"

#include "qfilter/kernel.h"
#include "fir_scaffold.h"

const qf_epfir_settings qf_epfir_defaults = QF_FIR_DEFAULTS_INIT;

qf_status qf_epfir_init(qf_epfir *f, const qf_epfir_settings *settings)
{
    if (!f) return QF_ERR_NULL;
    qf_status st = qfi_fir_init(&f->fir, settings ? settings : &qf_epfir_defaults, f->a, f->a4);
    if (st != QF_OK) return st;
    qf_epfir_reset(f);
    return QF_OK;
}

/* Virtual history for a (re)start: the first sample held still. The
 * virtual samples weigh in the kernel sum like real ones, so the ring in
 * use is filled, and only it: 2n entries, not the capacity. */
static void restart_orientation(void *self, qf_quat q)
{
    qf_epfir *f = self;
    for (int k = 0; k < 2 * f->fir.n; k++)
        f->q[k] = qfi_lane4_quat(q);
}

/* §3.3 on a steady sample q */
static int kernel(void *self, qf_quat q)
{
    qf_epfir *f = self;
    const int n = f->fir.n;
    const int h = qfi_fir_advance(&f->fir);
    /* q is sign-aligned with its predecessor by the guard (§3.2), so the
     * window lies in one hemisphere for motion below 90 degrees a step */
    f->q[h] = f->q[h + n] = qfi_lane4_quat(q);
    qf_quat sum = qfi_quat_lane4(qfi_lane4_weighted_sum(f->a4, &f->q[h + 1], n));
    float norm2 = qfi_dot(sum, sum);
    /* renormalisation (§3.3); a near-zero sum has no direction */
    f->fir.last.q = norm2 >= 1e-12f ? qfi_scale(sum, 1.0f / sqrtf(norm2))
                                    : qfi_quat_lane4(f->q[h + 1 + f->fir.past]);
    return h;
}

QFI_FIR_FAMILY_FUNCTIONS(epfir)
