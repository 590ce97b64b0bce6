/* SPDX-License-Identifier: MIT */
/*
 * Predictive double exponential smoothing, LaViola 2003, thesis eq. 4.7.
 *
 * Exact form implemented (docs/filters.md), per sample i with the guard's
 * unit, sign-aligned q_i:
 *     S_i  = alpha q_i + (1 - alpha) S_{i-1}
 *     S'_i = alpha S_i + (1 - alpha) S'_{i-1}           start: S = S' = q_s
 *     k = alpha / (1 - alpha)
 *     qhat(h) = (2 + h k) S_i - (1 + h k) S'_i = S_i + (1 + h k)(S_i - S'_i)
 *     lo = floor(tau), hi = ceil(tau), rho = tau - lo
 *     q_lo = qhat(lo) / |qhat(lo)|,  q_hi = qhat(hi) / |qhat(hi)|
 *     slerp (SDES): q = q_lo exp(rho log(q_lo^-1 q_hi))
 *     lerp  (EDES): q = normalise((1 - rho) q_lo + rho q_hi)   (thesis §5.2.2)
 *     positions:    p = S_p + (1 + tau k)(S_p - S'_p)
 *
 * Why this and not the letter of the printed eq. 4.7: the print divides
 * qhat by the ceiling "⌈qhat⌉" of a vector, which has no meaning; the text
 * around it says the filtered quaternions are renormalised onto the unit
 * sphere, so the norm |qhat| is meant. It also states the constraint
 * "tau <= 0", but tau is the number of samples predicted ahead (§4.3.3,
 * §5.2.2 samples tau in [0; 3]) and floor/ceil/rho are only a prediction
 * for tau >= 0, so tau >= 0 is meant. alpha is restricted to the open
 * interval: alpha = 0 passes no signal and alpha = 1 divides by zero in k
 * (§5.2.2).
 *
 * When rho == 0 (whole tau, the default tau = 1) q_lo == q_hi and both
 * interpolations are the identity, so the second prediction, the log/exp
 * and the second normalisation are skipped. Positions are linear in h, so
 * interpolating their floor/ceil predictions equals predicting at tau.
 *
 * Degenerate cases: if |qhat(lo)|, |qhat(hi)| or the lerp sum is below
 * 1e-6 the output is the input q_i (docs/filters.md). S and S' are convex
 * combinations of unit quaternions, so that needs a trend that cancels the
 * level, which real motion never produces. A position prediction that
 * overflows float restarts the position smoothing on the input position,
 * so no state is left non-finite.
 */
#include "qfilter/des.h"

#include <float.h>

#include "parse.h"
#include "des_plan.h"
#include "family.h"
#include "guard_inline.h"
#include "lane4.h"

const qf_des_settings qf_des_defaults = {QFI_DES_DEFAULTS};

qf_status qf_des_init(qf_des *f, const qf_des_settings *settings)
{
    const qf_des_settings *s = settings ? settings : &qf_des_defaults;
    const qf_status st = QFI_FAMILY_INIT(f, s, qfi_des_settings_valid(s), qf_guard_init);
    if (st != QF_OK) return st;
    const qfi_des_plan plan = qfi_des_plan_make(s);
    f->gain_lo = (float)plan.gain_lo;
    f->gain_hi = (float)plan.gain_hi;
    f->gain_pos = (float)plan.gain_pos;
    f->rho = (float)plan.rho;
    qf_des_reset(f);
    return QF_OK;
}

/* start or reset: S = S' = q, and qhat(h) = q for every h */
static void restart(qf_des *f, const qf_quat *q)
{
    f->s[0] = f->s2[0] = q->w;
    f->s[1] = f->s2[1] = q->x;
    f->s[2] = f->s2[2] = q->y;
    f->s[3] = f->s2[3] = q->z;
    f->pos_started = 0;
}

static void restart_position(qf_des *f, qf_vec3 p)
{
    f->sp[0] = f->sp2[0] = p.x;
    f->sp[1] = f->sp2[1] = p.y;
    f->sp[2] = f->sp2[2] = p.z;
    f->sp[3] = f->sp2[3] = 0.0f;
    f->pos_started = 1;
}

void qf_des_reset(qf_des *f)
{
    if (!f) return;
    QFI_FAMILY_RESET_STATES(f, qf_guard_reset, QF_QUAT_IDENTITY, qfi_vec3(0.0f, 0.0f, 0.0f),
                            restart, restart_position);
}

/* a steady position: S, S' update and the position prediction into
 * f->last.p; restarts on overflow. */
static inline void smooth_position(qf_des *f, qf_vec3 p, const qfi_family_scratch *k)
{
    (void)k; /* the gain is f->gain_pos */
    const float a = f->settings.alpha, b = 1.0f - a;
    const float in[4] = {p.x, p.y, p.z, 0.0f};
    float out[4];
    for (int c = 0; c < QFI_POSITION_LANES; c++) {
        f->sp[c] = a * in[c] + b * f->sp[c];
        f->sp2[c] = a * f->sp[c] + b * f->sp2[c];
        out[c] = f->sp[c] + f->gain_pos * (f->sp[c] - f->sp2[c]);
    }
    if (!(fabsf(out[0]) <= FLT_MAX && fabsf(out[1]) <= FLT_MAX && fabsf(out[2]) <= FLT_MAX)) {
        restart_position(f, p);
        f->last.p = p;
        return;
    }
    f->last.p = qfi_vec3(out[0], out[1], out[2]);
}

/* S + gain (S - S'), normalised; 0 if degenerate. */
static inline int predict_unit(const float s[4], const float s2[4], float gain, qf_quat *q)
{
    qf_quat v = qfi_quat(s[0] + gain * (s[0] - s2[0]), s[1] + gain * (s[1] - s2[1]),
                         s[2] + gain * (s[2] - s2[2]), s[3] + gain * (s[3] - s2[3]));
    float n2 = qfi_dot(v, v);
    if (!(n2 >= QFI_MIN_NORM2)) return 0;
    *q = qfi_scale(v, 1.0f / sqrtf(n2));
    return 1;
}

static qf_quat predict_orientation(const qf_des *f, qf_quat input)
{
    qf_quat q_lo, q_hi;
    if (!predict_unit(f->s, f->s2, f->gain_lo, &q_lo)) return input;
    if (f->rho == 0.0f) return q_lo;
    if (!predict_unit(f->s, f->s2, f->gain_hi, &q_hi)) return input;
    if (f->settings.interp == QF_INTERP_SLERP) {
        qf_vec3 w = qfi_log(qfi_between(q_lo, q_hi));
        return qfi_mul(q_lo, qfi_exp(qfi_v3_scale(w, f->rho)));
    }
    const float r = f->rho, r1 = 1.0f - f->rho;
    qf_quat m = qfi_quat(r1 * q_lo.w + r * q_hi.w, r1 * q_lo.x + r * q_hi.x,
                         r1 * q_lo.y + r * q_hi.y, r1 * q_lo.z + r * q_hi.z);
    float n2 = qfi_dot(m, m);
    if (!(n2 >= QFI_MIN_NORM2)) return input;
    return qfi_scale(m, 1.0f / sqrtf(n2));
}

/* a steady sample: S, S' on q, then the prediction */
static inline void kernel(qf_des *f, const qf_quat *q, qfi_family_scratch *k)
{
    (void)k; /* no per-step gains */
    const float a = f->settings.alpha, b = 1.0f - a;
    const float z[4] = {q->w, q->x, q->y, q->z};
    for (int c = 0; c < 4; c++) {
        f->s[c] = a * z[c] + b * f->s[c];
        f->s2[c] = a * f->s[c] + b * f->s2[c];
    }
    f->last.q = predict_orientation(f, *q);
}

qf_status qf_des_step(qf_des *f, const qf_sample *in, qf_pose *out)
{
    QFI_FAMILY_STEP(f, in, out, qfi_guard_admit, qf_quat, qf_vec3, restart, restart_position,
                    kernel, smooth_position);
}

qf_status qf_des_set(qf_des_settings *s, const char *key, const char *value)
{
    if (!s || !key || !value) return QF_ERR_NULL;
    qf_des_settings t = *s;
    if (qfp_eq(key, "alpha")) {
        if (qfp_float(value, &t.alpha) != QF_OK) return QF_ERR_PARAM;
    } else if (qfp_eq(key, "tau")) {
        if (qfp_float(value, &t.tau) != QF_OK) return QF_ERR_PARAM;
    } else if (qfp_eq(key, "interp")) {
        static const char *const interps[] = {"slerp", "lerp"}; /* qf_interp's order */
        const int v = qfp_choice(value, interps, 2);
        if (v < 0) return QF_ERR_PARAM;
        t.interp = (qf_interp)v;
    } else {
        return QF_ERR_PARAM;
    }
    if (!qfi_des_settings_valid(&t)) return QF_ERR_PARAM;
    *s = t;
    return QF_OK;
}
