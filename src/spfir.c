/* SPDX-License-Identifier: MIT */
#include "qfilter/spfir.h"

#include "qfilter/kernel.h"
#include "fir_scaffold.h"
#include "quat_fast.h"

const qf_spfir_settings qf_spfir_defaults = QF_FIR_DEFAULTS_INIT;

qf_status qf_spfir_init(qf_spfir *f, const qf_spfir_settings *settings)
{
    if (!f) return QF_ERR_NULL;
    qf_status st = qfi_fir_init(&f->fir, settings ? settings : &qf_spfir_defaults, f->a, f->a4);
    if (st != QF_OK) return st;
    for (int k = 0; k < QF_MAX_TAPS; k++)
        f->b[k] = 0.0f;
    st = qf_kernel_offset_mask(f->a, f->fir.past, f->fir.future, f->b);
    if (st != QF_OK) return st;
    for (int k = 0; k < QF_MAX_TAPS; k++)
        f->b4[k] = qfi_lane4(f->b[k], f->b[k], f->b[k], f->b[k]);
    qf_spfir_reset(f);
    return QF_OK;
}

/* Virtual history for a (re)start on q (§3.2 warm-up, docs/filters.md):
 * the first sample held still, i.e. every displacement (and the gain) zero. Nothing is
 * filled: the step reads only entries written since the restart (count of
 * them) and takes the virtual ones as zero displacements and q_start, so a
 * restart costs a few stores whatever the kernel length. */
static void restart_orientation(void *self, qf_quat q)
{
    qf_spfir *f = self;
    f->q[0] = f->q[f->fir.n] = q; /* both copies of slot 0 (the head) */
    f->q_start = q;
    f->gain = qfi_lane4(0.0f, 0.0f, 0.0f, 0.0f);
}

/* eq. 3.10-3.12 on a steady sample q */
static int kernel(void *self, qf_quat q)
{
    qf_spfir *f = self;
    const int n = f->fir.n;
    /* newest displacement omega = log(q_{i-1}^-1 q_i) (eq. 3.3); the guard
     * sign-aligned q_i, so this is the short arc */
    const qf_lane4 w = qfi_lane4_vec3(qfi_log_small(qfi_between(f->q[f->fir.head], q)));
    const int h = qfi_fir_advance(&f->fir);
    f->omega[h] = f->omega[h + n] = w;
    f->q[h] = f->q[h + n] = q;
    /* gain on the centre sample, eq. 3.12: the window [h+1, h+n] holds
     * omega_{i-n} .. omega_{i-1}; the mask b_{-L..R-1} covers the last n-1.
     * Of those, the newest `written` were computed since the restart; the
     * older ones are the virtual zeros, and since the sum runs oldest first,
     * leaving out its leading zero terms gives the same float result. */
    const int count = f->fir.count;
    const int written = count < n - 1 ? count : n - 1;
    const int skip = n - 1 - written;
    f->gain = qfi_lane4_weighted_sum_vec(&f->b4[skip], &f->omega[h + 2 + skip], written);
    /* the centre is virtual (the first sample) until count + 1 samples
     * reach back to it */
    const qf_quat centre = f->fir.past + count + 1 >= n ? f->q[h + 1 + f->fir.past] : f->q_start;
    f->fir.last.q = qfi_mul(centre, qfi_exp_small(qfi_vec3_lane4(f->gain)));
    return h;
}

QFI_FIR_FAMILY_FUNCTIONS(spfir)
