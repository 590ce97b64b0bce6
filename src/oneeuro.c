/* SPDX-License-Identifier: MIT */
#include "qfilter/oneeuro.h"

#include <float.h>

#include "family.h"
#include "guard_inline.h"
#include "oneeuro_plan.h"
#include "parse.h"
#include "quat_fast.h"

/* the defaults: oneeuro_plan.h says how they were measured */
const qf_oneeuro_settings qf_oneeuro_defaults = {QFI_ONEEURO_DEFAULTS};

/* Cap of r = 2π f dt in alpha: above it alpha rounds to 1 in float anyway,
 * and the cap turns an overflowing r (huge beta·speed, dt of days) into 1
 * instead of inf/inf. */
#define QFI_ALPHA_RATIO_CAP 1.0e30f
/* Velocities are clamped to this magnitude per component (m/s or rad/s):
 * their squared norm then stays finite, so the adaptive cutoff does. Real
 * motion is many orders of magnitude below; only absurd inputs (positions
 * near FLT_MAX, 1 ns apart) reach it. */
#define QFI_MAX_SPEED 1.0e18f

qf_status qf_oneeuro_init(qf_oneeuro *f, const qf_oneeuro_settings *settings)
{
    const qf_oneeuro_settings *s = settings ? settings : &qf_oneeuro_defaults;
    const qf_status st = QFI_FAMILY_INIT_GUARD(f, s, qfi_oneeuro_settings_valid(s), qf_guard_init);
    if (st != QF_OK) return st;
    f->min_cutoff_hz = s->min_cutoff_hz;
    f->beta = s->beta;
    f->d_cutoff_hz = s->d_cutoff_hz;
    f->beta_position = s->beta_position;
    qf_oneeuro_reset(f);
    return QF_OK;
}

/* start or reset on q (and p) */
static void restart(qf_oneeuro *f, qf_quat q, qf_vec3 p)
{
    f->q_hat = q;
    f->omega_hat = qfi_vec3(0.0f, 0.0f, 0.0f);
    /* without a position since the restart the guard hands over zero, the
     * "no position yet" output of every family */
    f->p_hat = p;
    f->v_hat = qfi_vec3(0.0f, 0.0f, 0.0f);
    f->position_live = f->guard.has_position;
}

void qf_oneeuro_reset(qf_oneeuro *f)
{
    if (!f) return;
    qf_guard_reset(&f->guard);
    restart(f, QF_QUAT_IDENTITY, qfi_vec3(0.0f, 0.0f, 0.0f)); /* no position: not live */
}

/* alpha(f) = 1/(1 + 1/(2π f dt)) (Casiez et al. 2012: smoothing factor of
 * a first-order low-pass with time constant 1/(2π f)), written as r/(1 + r) with r = 2π f dt: no
 * division by zero for r -> 0, and r is capped so that r -> inf gives 1, not inf/inf. The
 * comparison also maps a NaN r to the cap (r cannot be NaN for validated
 * settings; this is the second line of defence). */
static inline float qfi_alpha(float two_pi_dt, float cutoff_hz)
{
    float r = two_pi_dt * cutoff_hz;
    r = r < QFI_ALPHA_RATIO_CAP ? r : QFI_ALPHA_RATIO_CAP;
    return r / (1.0f + r);
}

/* v limited to [-limit, limit]; ±inf map to the limits */
static inline float qfi_clamp(float v, float limit)
{
    v = v < limit ? v : limit;
    return v > -limit ? v : -limit;
}

static void step_position(qf_oneeuro *f, qf_vec3 p, float inv_dt, float two_pi_dt, float alpha_d)
{
    if (!f->position_live) { /* first position since the (re)start: p̂ = p_s, v̂ = 0 */
        f->p_hat = p;
        f->v_hat = qfi_vec3(0.0f, 0.0f, 0.0f);
        f->position_live = 1;
        return;
    }
    /* p − p̂ overflows only for positions near FLT_MAX; clamped, the update
     * below stays finite and p̂ + a (p − p̂) keeps p̂ exact when p = p̂ */
    qf_vec3 d = qfi_v3_sub(p, f->p_hat);
    d = qfi_vec3(qfi_clamp(d.x, FLT_MAX), qfi_clamp(d.y, FLT_MAX), qfi_clamp(d.z, FLT_MAX));
    qf_vec3 v =
        qfi_vec3(qfi_clamp(d.x * inv_dt, QFI_MAX_SPEED), qfi_clamp(d.y * inv_dt, QFI_MAX_SPEED),
                 qfi_clamp(d.z * inv_dt, QFI_MAX_SPEED));
    f->v_hat = qfi_v3_madd(f->v_hat, alpha_d, qfi_v3_sub(v, f->v_hat));
    float speed = sqrtf(qfi_v3_dot(f->v_hat, f->v_hat));
    float a = qfi_alpha(two_pi_dt, f->min_cutoff_hz + f->beta_position * speed);
    f->p_hat = qfi_v3_madd(f->p_hat, a, d);
}

qf_status qf_oneeuro_step(qf_oneeuro *f, const qf_sample *in, qf_pose *out)
{
    if (!f || !in || !out) return QF_ERR_NULL;
    /* the time of the previous accepted sample, before the guard moves on */
    const int64_t t_prev = f->guard.t_prev_ns;
    qf_quat q;
    qf_vec3 p;
    qf_status st = qfi_guard_admit(&f->guard, in, &q, &p);
    if (st > QF_RESET_GAP) { /* QF_REJECT_*: the previous output (stable values, types.h) */
        out->q = f->q_hat;
        out->p = f->p_hat;
        return st;
    }
    if (st == QF_OK) {
        /* the guard admits only t > t_prev: dt > 0. Unsigned difference: no
         * overflow for any pair of int64 timestamps. */
        const uint64_t dt_ns = (uint64_t)in->t_ns - (uint64_t)t_prev;
        /* below 2^32 ns (4.3 s, every ordinary interval) the 32-bit
         * conversion gives the same float and is one instruction on 32-bit
         * cores, where the 64-bit one is a library call */
        float dt = (dt_ns <= UINT32_MAX ? (float)(uint32_t)dt_ns : (float)dt_ns) * 1e-9f;
        float inv_dt = 1.0f / dt;
        float two_pi_dt = 2.0f * QFI_PI * dt;
        float alpha_d = qfi_alpha(two_pi_dt, f->d_cutoff_hz);
        /* one log serves both the velocity and the slerp; the lag q̂⁻¹ q is
         * a small rotation in ordinary motion, where the polynomial kernels
         * of quat_fast.h apply (they fall back to qfi_log/qfi_exp beyond) */
        qf_vec3 half = qfi_log_small(qfi_between(f->q_hat, q));
        /* ω = 2 log(q̂⁻¹ q)/dt: |half| <= π/2 and dt >= 1 ns keep it finite */
        qf_vec3 omega = qfi_v3_scale(half, 2.0f * inv_dt);
        f->omega_hat = qfi_v3_madd(f->omega_hat, alpha_d, qfi_v3_sub(omega, f->omega_hat));
        float speed = sqrtf(qfi_v3_dot(f->omega_hat, f->omega_hat));
        float a = qfi_alpha(two_pi_dt, f->min_cutoff_hz + f->beta * speed);
        /* slerp(q̂, q, a) = q̂ exp(a log(q̂⁻¹ q)); renormalised so rounding
         * cannot drift the output off the unit sphere over long runs */
        f->q_hat = qfi_normalize_fast(qfi_mul(f->q_hat, qfi_exp_small(qfi_v3_scale(half, a))));
        if (f->guard.has_position) step_position(f, p, inv_dt, two_pi_dt, alpha_d);
    } else { /* start (QF_WARMUP) or QF_RESET_* */
        restart(f, q, p);
        if (st == QF_WARMUP) st = QF_OK; /* warm-up length 1 */
    }
    out->q = f->q_hat;
    out->p = f->p_hat;
    return st;
}

static qf_status set_checked(float *dst, const char *value, int (*ok)(float))
{
    float v;
    if (qfp_float(value, &v) != QF_OK || !ok(v)) return QF_ERR_PARAM;
    *dst = v;
    return QF_OK;
}

qf_status qf_oneeuro_set(qf_oneeuro_settings *s, const char *key, const char *value)
{
    if (!s || !key || !value) return QF_ERR_NULL;
    if (qfp_eq(key, "min_cutoff"))
        return set_checked(&s->min_cutoff_hz, value, qfi_oneeuro_cutoff_ok);
    if (qfp_eq(key, "beta")) return set_checked(&s->beta, value, qfi_oneeuro_beta_ok);
    if (qfp_eq(key, "d_cutoff")) return set_checked(&s->d_cutoff_hz, value, qfi_oneeuro_cutoff_ok);
    if (qfp_eq(key, "beta_position"))
        return set_checked(&s->beta_position, value, qfi_oneeuro_beta_ok);
    return QF_ERR_PARAM;
}
