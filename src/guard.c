#include "qfilter/guard.h"

#include <math.h>

#include "quat_inline.h"

/* unit_tolerance 0.05, max_jump 90 degrees, max_gap 250 ms */
const qf_guard_settings qf_guard_defaults = QF_GUARD_DEFAULTS_INIT;

qf_status qf_guard_init(qf_guard *g, const qf_guard_settings *settings)
{
    if (!g) return QF_ERR_NULL;
    const qf_guard_settings *s = settings ? settings : &qf_guard_defaults;
    if (!(s->unit_tolerance > 0.0f && s->unit_tolerance < 1.0f)) return QF_ERR_PARAM;
    if (!(s->max_jump_rad <= 3.14159265358979f) || s->max_jump_rad != s->max_jump_rad)
        return QF_ERR_PARAM;
    g->settings = *s;
    /* dot(q_prev, q) = cos(angle / 2) for sign-aligned unit quaternions */
    g->cos_half_jump = s->max_jump_rad > 0.0f ? cosf(0.5f * s->max_jump_rad) : -2.0f;
    qf_guard_reset(g);
    return QF_OK;
}

void qf_guard_reset(qf_guard *g)
{
    if (!g) return;
    g->started = 0;
    g->t_prev_ns = 0;
    g->q_prev = QF_QUAT_IDENTITY;
    g->has_position = 0;
    g->p_prev = (qf_vec3){0.0f, 0.0f, 0.0f};
}

static int finite3(qf_vec3 v) { return isfinite(v.x) && isfinite(v.y) && isfinite(v.z); }

qf_status qf_guard_admit(qf_guard *g, const qf_sample *in, qf_sample *clean)
{
    if (!g || !in || !clean) return QF_ERR_NULL;
    if (in->flags & QF_SAMPLE_LOST) return QF_REJECT_LOST;
    qf_quat q = in->q;
    if (!(isfinite(q.w) && isfinite(q.x) && isfinite(q.y) && isfinite(q.z)))
        return QF_REJECT_NONFINITE;
    if ((in->flags & QF_SAMPLE_POSITION) && !finite3(in->p)) return QF_REJECT_NONFINITE;
    float n2 = qfi_dot(q, q);
    if (n2 < 1e-12f) return QF_REJECT_ZERO;
    float lo = 1.0f - g->settings.unit_tolerance, hi = 1.0f + g->settings.unit_tolerance;
    if (n2 < lo * lo || n2 > hi * hi) return QF_REJECT_NONUNIT;
    q = qfi_scale(q, 1.0f / sqrtf(n2));

    qf_status st = QF_OK;
    if (!g->started) {
        st = QF_WARMUP;
    } else {
        if (in->t_ns <= g->t_prev_ns) return QF_REJECT_TIME;
        float d = qfi_dot(g->q_prev, q);
        if (d < 0.0f) { /* antipodal representative: same rotation (§3.2) */
            q = qfi_scale(q, -1.0f);
            d = -d;
        }
        if (g->settings.max_gap_ns > 0 &&
            (uint64_t)in->t_ns - (uint64_t)g->t_prev_ns > (uint64_t)g->settings.max_gap_ns)
            st = QF_RESET_GAP;
        else if (d < g->cos_half_jump)
            st = QF_RESET_JUMP;
    }
    g->started = 1;
    g->t_prev_ns = in->t_ns;
    g->q_prev = q;
    if (st != QF_OK) g->has_position = 0;
    if (in->flags & QF_SAMPLE_POSITION) {
        g->has_position = 1;
        g->p_prev = in->p;
    }
    *clean = *in;
    clean->q = q;
    /* a sample without position repeats the last one, so position filters
     * run on every accepted sample once any position was seen */
    clean->p = g->p_prev;
    return st;
}
