/* SPDX-License-Identifier: MIT */
#include "qfilter/fx_spfir.h"

#include <math.h>

#include "fx_fir_scaffold.h"
#include "fx_inline.h"

const qf_fx_spfir_settings qf_fx_spfir_defaults = QF_FIR_DEFAULTS_INIT;

/* v in Q(31-frac).frac if |v| < limit */
static int to_fixed(float v, float limit, double one, int32_t *out)
{
    if (!(fabsf(v) < limit)) return 0;
    *out = (int32_t)lrint((double)v * one);
    return 1;
}

qf_status qfi_fx_fir_kernel(const qf_fir_settings *s, int32_t *a, int32_t *b, int *past,
                            int *future)
{
    float af[QF_MAX_TAPS], bf[QF_MAX_TAPS];
    int L = 0, R = 0;
    qf_status st = qf_kernel_window(s->kernel, s->length, s->future, af, &L, &R);
    if (st != QF_OK) return st;
    const int n = L + R + 1;
    float sum_a = 0.0f, sum_b = 0.0f;
    for (int k = 0; k < QF_MAX_TAPS; k++)
        a[k] = 0;
    for (int k = 0; k < n; k++) {
        if (!to_fixed(af[k], 1.999f, 1073741824.0, &a[k])) return QF_ERR_PARAM;
        sum_a += fabsf(af[k]);
    }
    if (!(sum_a <= 3.99f)) return QF_ERR_PARAM;
    if (b) {
        st = qf_kernel_offset_mask(af, L, R, bf);
        if (st != QF_OK) return st;
        for (int k = 0; k < QF_MAX_TAPS; k++)
            b[k] = 0;
        for (int k = 0; k < n - 1; k++) {
            if (!to_fixed(bf[k], 3.999f, 536870912.0, &b[k])) return QF_ERR_PARAM;
            sum_b += fabsf(bf[k]);
        }
        if (!(sum_b <= 40.0f)) return QF_ERR_PARAM;
    }
    *past = L;
    *future = R;
    return QF_OK;
}

qf_status qf_fx_spfir_init(qf_fx_spfir *f, const qf_fx_spfir_settings *settings)
{
    if (!f) return QF_ERR_NULL;
    const qf_status st =
        qfi_fx_fir_init(&f->fir, settings ? settings : &qf_fx_spfir_defaults, f->a, f->b);
    if (st != QF_OK) return st;
    /* the mask sum fits Q3.28 in int32 when sum |b| pi/2 < 8 (every
     * displacement is a short-arc log, |omega| <= pi/2), with room for the
     * rounding of the 32 terms */
    float sum_b = 0.0f;
    for (int k = 0; k < f->fir.n - 1; k++)
        sum_b += fabsf((float)f->b[k] / 536870912.0f);
    f->mask_sum32 = sum_b <= 5.0f;
    qf_fx_spfir_reset(f);
    return QF_OK;
}

/* the first sample held still (§3.2 warm-up): every displacement zero */
static void restart_orientation(qf_fx_spfir *f, qf_fx_quat q)
{
    const qf_fx_vec3 zero = {0, 0, 0};
    for (int k = 0; k < 2 * qfi_fx_fir_ring_taps(&f->fir); k++) {
        f->omega[k] = zero;
        f->q[k] = q;
    }
}

/* a steady sample q (position p) */
static qf_status kernel(qf_fx_spfir *f, const qf_fx_quat *q, const qf_fx_pos *p, qf_fx_pose *out)
{
    const int n = f->fir.n;
    /* omega = log(q_{i-1}^-1 q_i), eq. 3.3 (short arc: q is sign-aligned) */
    const qf_fx_vec3 w = qfi_fx_log(qfi_fx_between_unit(f->q[f->fir.head], *q));
    const int h = qfi_fx_fir_advance(&f->fir);
    f->omega[h] = f->omega[h + n] = w;
    f->q[h] = f->q[h + n] = *q;
    /* eq. 3.12: sum over the last n-1 displacements with the mask b */
    const qf_fx_vec3 *om = &f->omega[h + 2];
    qf_fx_vec3 gain;
    if (f->mask_sum32) {
        gain = qfi_fx_tap_sum32(f->b, om, n - 1, 29); /* Q2.29 x Q3.28 -> Q3.28 */
    } else {
        int64_t gx = 0, gy = 0, gz = 0;
        for (int k = 0; k < n - 1; k++) {
            gx += qfi_fx_mul64(f->b[k], om[k].x);
            gy += qfi_fx_mul64(f->b[k], om[k].y);
            gz += qfi_fx_mul64(f->b[k], om[k].z);
        }
        gain.x = qfi_fx_sat32(gx >> 29);
        gain.y = qfi_fx_sat32(gy >> 29);
        gain.z = qfi_fx_sat32(gz >> 29);
    }
    f->fir.last.q = qfi_fx_mul_unit(f->q[h + 1 + f->fir.past], qfi_fx_exp(gain));
    return qfi_fx_fir_finish(&f->fir, f->p, f->a, h, *p, out);
}

QFI_FX_FIR_FAMILY_FUNCTIONS(spfir)
