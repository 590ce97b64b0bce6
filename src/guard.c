/* SPDX-License-Identifier: MIT */
#include "qfilter/guard.h"

#include <math.h>

#include "guard_inline.h"

/* unit_tolerance 0.05, max_jump 90 degrees, max_gap 250 ms */
const qf_guard_settings qf_guard_defaults = QF_GUARD_DEFAULTS_INIT;

qf_status qf_guard_check_settings(const qf_guard_settings *s)
{
    if (!s) return QF_ERR_NULL;
    if (!(s->unit_tolerance > 0.0f && s->unit_tolerance < 1.0f)) return QF_ERR_PARAM;
    if (!(s->max_jump_rad <= 3.14159265358979f) || s->max_jump_rad != s->max_jump_rad)
        return QF_ERR_PARAM;
    return QF_OK;
}

qf_status qf_guard_init(qf_guard *g, const qf_guard_settings *settings)
{
    if (!g) return QF_ERR_NULL;
    const qf_guard_settings *s = settings ? settings : &qf_guard_defaults;
    if (qf_guard_check_settings(s) != QF_OK) return QF_ERR_PARAM;
    g->settings = *s;
    /* dot(q_prev, q) = cos(angle / 2) for sign-aligned unit quaternions */
    g->cos_half_jump = s->max_jump_rad > 0.0f ? cosf(0.5f * s->max_jump_rad) : -2.0f;
    /* the norm test compares squared norms: no sqrt on the reject path */
    qfi_guard_thresholds(s, &g->norm2_lo, &g->norm2_hi, &g->max_gap_u);
    qf_guard_reset(g);
    return QF_OK;
}

void qfi_guard_thresholds(const qf_guard_settings *s, float *norm2_lo, float *norm2_hi,
                          uint64_t *max_gap_u)
{
    const float lo = (1.0f - s->unit_tolerance) * (1.0f - s->unit_tolerance);
    *norm2_lo = lo < 1e-12f ? 1e-12f : lo;
    *norm2_hi = (1.0f + s->unit_tolerance) * (1.0f + s->unit_tolerance);
    *max_gap_u = s->max_gap_ns > 0 ? (uint64_t)s->max_gap_ns : UINT64_MAX;
}

void qf_guard_reset(qf_guard *g)
{
    if (g) QFI_GUARD_RESET(g, QF_QUAT_IDENTITY, qfi_vec3(0.0f, 0.0f, 0.0f));
}

qf_status qfi_guard_behind(int64_t t, int64_t t_prev, uint64_t max_gap_u, int *run,
                           int64_t *t_run_ns)
{
    /* unsigned differences: no overflow for any pair of int64 times */
    const uint64_t behind = (uint64_t)t_prev - (uint64_t)t; /* t <= t_prev */
    /* a duplicate, or reordering within max_gap: not a new timeline */
    if (behind <= (max_gap_u == UINT64_MAX ? 0u : max_gap_u)) return QF_REJECT_TIME;
    if (*run > 0 && t == *t_run_ns) return QF_REJECT_TIME; /* a duplicate of the newest */
    if (*run > 0 && t > *t_run_ns && (uint64_t)t - (uint64_t)*t_run_ns <= max_gap_u)
        (*run)++;
    else
        *run = 1;
    *t_run_ns = t;
    if (*run < QF_GUARD_RESTART_RUN) return QF_REJECT_TIME;
    *run = 0;
    return QF_RESET_GAP;
}

qf_status qfi_guard_classify(qf_quat q, float n2)
{
    if (!(isfinite(q.w) && isfinite(q.x) && isfinite(q.y) && isfinite(q.z)))
        return QF_REJECT_NONFINITE;
    if (n2 < 1e-12f) return QF_REJECT_ZERO;
    return QF_REJECT_NONUNIT; /* includes finite components whose norm overflows */
}

qf_status qf_guard_admit(qf_guard *g, const qf_sample *in, qf_sample *clean)
{
    if (!g || !in || !clean) return QF_ERR_NULL;
    qf_quat q;
    qf_vec3 p;
    qf_status st = qfi_guard_admit(g, in, &q, &p);
    if (qf_status_is_reject(st)) return st;
    clean->t_ns = in->t_ns;
    clean->q = q;
    clean->p = p;
    clean->flags = in->flags;
    return st;
}
