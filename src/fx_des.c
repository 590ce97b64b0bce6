/* SPDX-License-Identifier: MIT */
#include "qfilter/fx_des.h"

#include <math.h>

#include "des_plan.h"
#include "family.h"
#include "fx_inline.h"

const qf_fx_des_settings qf_fx_des_defaults = {QFI_DES_DEFAULTS};

qf_status qf_fx_des_init(qf_fx_des *f, const qf_fx_des_settings *settings)
{
    const qf_des_settings *s = settings ? settings : &qf_fx_des_defaults;
    /* the float family's rules: every accepted setting fits the formats */
    const qf_status st = QFI_FAMILY_INIT(f, s, qfi_des_settings_valid(s), qf_fx_guard_init);
    if (st != QF_OK) return st;
    const qfi_des_plan plan = qfi_des_plan_make(s);
    f->alpha = (int32_t)lrint((double)s->alpha * 1073741824.0);
    f->beta = QF_FX_ONE - f->alpha;
    f->gain_lo = (int64_t)llrint(plan.gain_lo * 1073741824.0);
    f->gain_hi = (int64_t)llrint(plan.gain_hi * 1073741824.0);
    f->gain_pos = (int64_t)llrint(plan.gain_pos * 1073741824.0);
    f->rho_q24 = (int32_t)lrint(plan.rho * 16777216.0);
    f->rho_q30 = (int32_t)lrint(plan.rho * 1073741824.0);
    qf_fx_des_reset(f);
    return QF_OK;
}

/* S = S' = q: qhat(h) = q for every h; the positions not started */
static void restart(qf_fx_des *f, const qf_fx_quat *q)
{
    f->s[0] = f->s2[0] = q->w;
    f->s[1] = f->s2[1] = q->x;
    f->s[2] = f->s2[2] = q->y;
    f->s[3] = f->s2[3] = q->z;
    f->pos_started = 0;
}

static void restart_position(qf_fx_des *f, qf_fx_pos p)
{
    f->sp[0] = f->sp2[0] = p.x;
    f->sp[1] = f->sp2[1] = p.y;
    f->sp[2] = f->sp2[2] = p.z;
    f->pos_started = 1;
}

void qf_fx_des_reset(qf_fx_des *f)
{
    if (!f) return;
    QFI_FAMILY_RESET_STATES(f, qf_fx_guard_reset, QF_FX_QUAT_IDENTITY, qfi_fx_pos(0, 0, 0), restart,
                            restart_position);
}

/* base + g d with g int64 Q30 split in integer and fraction: exact in int64
 * for |g| <= 2^31, |d| <= 2^32 */
static inline int64_t trend(int64_t base, int64_t g, int64_t d)
{
    return base + (g >> 30) * d + (((g & (QF_FX_ONE - 1)) * d) >> 30);
}

/* a steady position: S_p, S'_p and the prediction into f->last.p */
static inline void smooth_position(qf_fx_des *f, qf_fx_pos p, const qfi_family_scratch *k)
{
    (void)k; /* the gain is f->gain_pos */
    const int32_t in[3] = {p.x, p.y, p.z};
    int64_t o[3];
    for (int c = 0; c < 3; c++) {
        f->sp[c] =
            (int32_t)((qfi_fx_mul64(f->alpha, in[c]) + qfi_fx_mul64(f->beta, f->sp[c])) >> 30);
        f->sp2[c] =
            (int32_t)((qfi_fx_mul64(f->alpha, f->sp[c]) + qfi_fx_mul64(f->beta, f->sp2[c])) >> 30);
        o[c] = trend(f->sp[c], f->gain_pos, (int64_t)f->sp[c] - f->sp2[c]);
    }
    for (int c = 0; c < 3; c++) {
        if (o[c] > INT32_MAX || o[c] < INT32_MIN) { /* beyond Q11.20: restart there */
            restart_position(f, p);
            f->last.p = p;
            return;
        }
    }
    f->last.p = qfi_fx_pos((int32_t)o[0], (int32_t)o[1], (int32_t)o[2]);
}

static inline int predict_unit(const qf_fx_des *f, int64_t g, qf_fx_quat *q)
{
    int64_t v[4];
    for (int c = 0; c < 4; c++)
        v[c] = trend(f->s[c], g, (int64_t)f->s[c] - f->s2[c]);
    return qfi_fx_normalise64(v, q);
}

static qf_fx_quat predict_orientation(const qf_fx_des *f, qf_fx_quat input)
{
    qf_fx_quat q_lo, q_hi;
    if (!predict_unit(f, f->gain_lo, &q_lo)) return input;
    if (f->rho_q30 == 0) return q_lo;
    if (!predict_unit(f, f->gain_hi, &q_hi)) return input;
    if (f->settings.interp == QF_INTERP_SLERP)
        return qfi_fx_mul_unit(
            q_lo, qfi_fx_exp_scaled(qfi_fx_log(qfi_fx_between_unit(q_lo, q_hi)), f->rho_q24));
    const int64_t r = f->rho_q30, r1 = QF_FX_ONE - f->rho_q30;
    const int64_t m[4] = {(r1 * q_lo.w + r * q_hi.w) >> 30, (r1 * q_lo.x + r * q_hi.x) >> 30,
                          (r1 * q_lo.y + r * q_hi.y) >> 30, (r1 * q_lo.z + r * q_hi.z) >> 30};
    qf_fx_quat out;
    if (!qfi_fx_normalise64(m, &out)) return input;
    return out;
}

/* a steady sample: S, S' on q, then the prediction */
static inline void kernel(qf_fx_des *f, const qf_fx_quat *q, qfi_family_scratch *k)
{
    (void)k; /* no per-step gains */
    const int32_t z[4] = {q->w, q->x, q->y, q->z};
    for (int c = 0; c < 4; c++) {
        f->s[c] = (int32_t)((qfi_fx_mul64(f->alpha, z[c]) + qfi_fx_mul64(f->beta, f->s[c])) >> 30);
        f->s2[c] =
            (int32_t)((qfi_fx_mul64(f->alpha, f->s[c]) + qfi_fx_mul64(f->beta, f->s2[c])) >> 30);
    }
    f->last.q = predict_orientation(f, *q);
}

qf_status qf_fx_des_step(qf_fx_des *f, const qf_fx_sample *in, qf_fx_pose *out)
{
    QFI_FAMILY_STEP(f, in, out, qf_fx_guard_admit, qf_fx_quat, qf_fx_pos, restart, restart_position,
                    kernel, smooth_position);
}

qf_status qf_fx_des_set(qf_fx_des_settings *s, const char *key, const char *value)
{
    return qf_des_set(s, key, value);
}
