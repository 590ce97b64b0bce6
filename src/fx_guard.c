/* SPDX-License-Identifier: MIT */
#include "qfilter/fx_guard.h"

#include <math.h>

#include "fx_inline.h"
#include "guard_inline.h"

/* 2^58 and 2^60 as doubles for the one-time conversions at init */
#define Q58 288230376151711744.0
#define Q60 1152921504606846976.0

/* 1/sqrt(1 + e) for |q| within the default unit tolerance, |q| in
 * [0.95, 1.05] (e = |q|^2 - 1 in [-0.0975, 0.1025]): degree 6, refitted
 * against its integer evaluation (Horner with qfi_fx_mulsp; tools: numpy):
 * relative error <= 3e-9, 1 exactly at e = 0. A tenth of the cost of the
 * general seed + two Newton steps on ARMv6-M, whose 64-bit products take
 * four MULS each. */
static const int32_t rsqrt1p_coef[7] = {1073741824, -536870935, 402653101, -335524868,
                                        293620910,  -268166828, 242738115};
#define RSQRT1P_E_LO (-104689827) /* (0.95^2 - 1) in Q1.30 */
#define RSQRT1P_E_HI 110058536    /* (1.05^2 - 1) */

/* q / |q| for an admitted q (n2 = |q|^2 in Q58): the polynomial near unit
 * length, the general normaliser beyond (tolerances above 0.05) */
static qf_fx_quat unit_of(qf_fx_quat q, uint64_t n2)
{
    const int64_t e = ((int64_t)n2 - ((int64_t)1 << 58)) >> 28; /* Q1.30 */
    if (e < RSQRT1P_E_LO || e > RSQRT1P_E_HI) return qfi_fx_scale_unit(q, n2);
    const qfi_fx_sp es = qfi_fx_split((int32_t)e);
    int32_t r = rsqrt1p_coef[6];
    for (int k = 5; k >= 0; k--)
        r = rsqrt1p_coef[k] + qfi_fx_mulsp(qfi_fx_split(r), es, 30);
    const qfi_fx_sp rs = qfi_fx_split(r);
    qf_fx_quat u = {
        qfi_fx_mulsp_rn(qfi_fx_split(q.w), rs, 30), qfi_fx_mulsp_rn(qfi_fx_split(q.x), rs, 30),
        qfi_fx_mulsp_rn(qfi_fx_split(q.y), rs, 30), qfi_fx_mulsp_rn(qfi_fx_split(q.z), rs, 30)};
    return u;
}

qf_status qf_fx_guard_init(qf_fx_guard *g, const qf_guard_settings *settings)
{
    if (!g) return QF_ERR_NULL;
    const qf_guard_settings *s = settings ? settings : &qf_guard_defaults;
    if (qf_guard_check_settings(s) != QF_OK) return QF_ERR_PARAM; /* the float guard's rules */
    g->settings = *s;
    /* the float guard's thresholds (float arithmetic), then in fixed point */
    float lo, hi;
    qfi_guard_thresholds(s, &lo, &hi, &g->max_gap_u);
    g->norm2_lo_q58 = (uint64_t)((double)lo * Q58);
    g->norm2_hi_q58 = (uint64_t)((double)hi * Q58);
    g->cos_half_jump_q60 =
        s->max_jump_rad > 0.0f ? (int64_t)((double)cosf(0.5f * s->max_jump_rad) * Q60) : INT64_MIN;
    qf_fx_guard_reset(g);
    return QF_OK;
}

void qf_fx_guard_reset(qf_fx_guard *g)
{
    if (g) QFI_GUARD_RESET(g, QF_FX_QUAT_IDENTITY, qfi_fx_pos(0, 0, 0));
}

qf_status qf_fx_guard_norm_status(const qf_fx_guard *g, qf_fx_quat q)
{
    const uint64_t n2 = qfi_fx_norm2_q58(q);
    if (n2 >= g->norm2_lo_q58 && n2 <= g->norm2_hi_q58) return QF_OK;
    return n2 < QFI_FX_MIN_NORM2_Q58 ? QF_REJECT_ZERO : QF_REJECT_NONUNIT;
}

qf_status qf_fx_guard_admit(qf_fx_guard *g, const qf_fx_sample *in, qf_fx_quat *q, qf_fx_pos *p)
{
    if (!g || !in || !q || !p) return QF_ERR_NULL;
    const uint32_t flags = in->flags;
    if (flags & QF_SAMPLE_LOST) return QF_REJECT_LOST;
    const uint64_t n2 = qfi_fx_norm2_q58(in->q);
    if (!(n2 >= g->norm2_lo_q58 && n2 <= g->norm2_hi_q58))
        return n2 < QFI_FX_MIN_NORM2_Q58 ? QF_REJECT_ZERO : QF_REJECT_NONUNIT;
    qf_status st = QF_WARMUP;
    qf_fx_quat u = unit_of(in->q, n2);
    if (g->started) {
        QFI_GUARD_TIMELINE_OR_RETURN(g, in->t_ns, st); /* the float guard's rules */
        const qf_fx_quat r = g->q_prev;
        int64_t c = qfi_fx_mul64(r.w, u.w) + qfi_fx_mul64(r.x, u.x) + qfi_fx_mul64(r.y, u.y) +
                    qfi_fx_mul64(r.z, u.z); /* cos(angle/2), Q60 */
        if (c < 0) {
            /* -q is the representative nearest the previous sample (§3.2) */
            u.w = qfi_fx_neg(u.w);
            u.x = qfi_fx_neg(u.x);
            u.y = qfi_fx_neg(u.y);
            u.z = qfi_fx_neg(u.z);
            c = -c;
        }
        if (st == QF_OK && c < g->cos_half_jump_q60) st = QF_RESET_JUMP;
    }
    g->started = 1;
    g->run = 0;
    g->t_prev_ns = in->t_ns;
    g->q_prev = u;
    *q = u;
    if (st != QF_OK) g->has_position = 0;
    if (flags & QF_SAMPLE_POSITION) {
        g->has_position = 1;
        g->p_prev = in->p;
    }
    *p = g->has_position ? g->p_prev : qfi_fx_pos(0, 0, 0);
    return st;
}
