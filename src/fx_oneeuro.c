/* SPDX-License-Identifier: MIT */
#include "qfilter/fx_oneeuro.h"

#include <math.h>

#include "family.h"
#include "fx_recip.h"
#include "oneeuro_plan.h"

const qf_fx_oneeuro_settings qf_fx_oneeuro_defaults = {QFI_ONEEURO_DEFAULTS};

/* |ω| <= 2 (π/2) / 1 ns < 2^31.6 rad/s: Q28 values below 2^59.6; the
 * limit only guards the arithmetic (the float filter clamps at 1e18) */
#define OMEGA_LIMIT_Q28 ((int64_t)1 << 61)
/* v = (p - p̂)/dt: |p - p̂| < 4096 m, so up to 4.1e12 m/s at dt = 1 ns;
 * saturated at 2^61 in Q20 (2.2e12 m/s) so v - v̂ fits int64 */
#define SPEED_LIMIT_Q20 ((int64_t)1 << 61)

/* x > 0 (or 0) as m 2^e, at init (float arithmetic at init only) */
static qf_fx_oneeuro_coef coef_of(double x)
{
    qf_fx_oneeuro_coef c = {0, 0};
    if (!(x > 0.0)) return c;
    int e;
    const double f = frexp(x, &e); /* [1/2, 1) */
    const double m = ldexp(f, 32);
    c.m = m >= 4294967295.0 ? 4294967295u : (uint32_t)llrint(m);
    c.e = e - 32;
    return c;
}

static qfi_fx_uf uf(qf_fx_oneeuro_coef c)
{
    const qfi_fx_uf u = {c.m, c.e};
    return u;
}

qf_status qf_fx_oneeuro_init(qf_fx_oneeuro *f, const qf_fx_oneeuro_settings *settings)
{
    const qf_oneeuro_settings *s = settings ? settings : &qf_fx_oneeuro_defaults;
    /* the float family's rules; every accepted setting is representable */
    const qf_status st = QFI_FAMILY_INIT(f, s, qfi_oneeuro_settings_valid(s), qf_fx_guard_init);
    if (st != QF_OK) return st;
    /* r = 2π f dt with dt in ns: 2π f 1e-9 per ns */
    const double per_ns = 2.0 * 3.14159265358979323846 * 1e-9;
    f->k_d = coef_of(per_ns * (double)s->d_cutoff_hz);
    f->k_min = coef_of(per_ns * (double)s->min_cutoff_hz);
    f->k_beta = coef_of(per_ns * (double)s->beta);
    f->k_beta_p = coef_of(per_ns * (double)s->beta_position);
    qf_fx_oneeuro_reset(f);
    return QF_OK;
}

/* start or reset on q (and p) */
static void restart(qf_fx_oneeuro *f, qf_fx_quat q, qf_fx_pos p)
{
    f->last.q = q;
    f->last.p = p; /* zero when no position arrived since the restart */
    for (int c = 0; c < 3; c++)
        f->omega_hat[c] = f->v_hat[c] = 0;
    f->position_live = f->guard.has_position;
}

void qf_fx_oneeuro_reset(qf_fx_oneeuro *f)
{
    if (!f) return;
    qf_fx_guard_reset(&f->guard);
    restart(f, QF_FX_QUAT_IDENTITY, qfi_fx_pos(0, 0, 0)); /* no position: not live */
}

/* 1/(1 + r) in Q1.30 for r = dt (k + kv speed) (Casiez et al.: alpha(f) =
 * r/(1 + r) = 1 - 1/(1 + r), the smoothing factor of a first-order low-pass
 * with time constant 1/(2π f)); speed may be 0 */
static int32_t one_minus_alpha(qfi_fx_uf dt, qfi_fx_uf k, qfi_fx_uf kv, qfi_fx_uf speed)
{
    const qfi_fx_uf one = {1u << 31, -31};
    const qfi_fx_uf r = qfi_fx_uf_mul(dt, qfi_fx_uf_add(k, qfi_fx_uf_mul(kv, speed)));
    return qfi_fx_uf_to_unit_q30(qfi_fx_uf_recip(qfi_fx_uf_add(one, r)));
}

/* x̂ <- x̂ + alpha (x - x̂), alpha = 1 - g in Q1.30 (the velocity estimates):
 * x and x̂ stay within ±limit < 2^62, so x - x̂ fits int64 */
static void smooth3(int64_t hat[3], const int64_t x[3], int32_t g)
{
    const int32_t alpha = QF_FX_ONE - g;
    for (int c = 0; c < 3; c++)
        hat[c] += qfi_fx_mul_q30_64(x[c] - hat[c], alpha);
}

static void step_position(qf_fx_oneeuro *f, qf_fx_pos p, qfi_fx_uf dt, qfi_fx_uf per_s, int32_t g_d)
{
    if (!f->position_live) { /* first position since the (re)start: p̂ = p, v̂ = 0 */
        f->last.p = p;
        for (int c = 0; c < 3; c++)
            f->v_hat[c] = 0;
        f->position_live = 1;
        return;
    }
    const int32_t in[3] = {p.x, p.y, p.z};
    int32_t *hat[3] = {&f->last.p.x, &f->last.p.y, &f->last.p.z};
    int64_t d[3], v[3];
    for (int c = 0; c < 3; c++) {
        d[c] = (int64_t)in[c] - *hat[c];                      /* |d| < 2^32 */
        v[c] = qfi_fx_uf_scale(d[c], per_s, SPEED_LIMIT_Q20); /* Q20 m/s */
    }
    smooth3(f->v_hat, v, g_d);
    const qfi_fx_uf speed = qfi_fx_uf_norm3(f->v_hat, 20);
    const int32_t alpha = QF_FX_ONE - one_minus_alpha(dt, uf(f->k_min), uf(f->k_beta_p), speed);
    /* p̂ + alpha (p - p̂) stays between p̂ and p: inside Q11.20 (the sum in
     * int64: p - p̂ and its scaled part may exceed int32) */
    for (int c = 0; c < 3; c++)
        *hat[c] = (int32_t)(*hat[c] + qfi_fx_mul_q30_64(d[c], alpha));
}

qf_status qf_fx_oneeuro_step(qf_fx_oneeuro *f, const qf_fx_sample *in, qf_fx_pose *out)
{
    if (!f || !in || !out) return QF_ERR_NULL;
    const int64_t t_prev = f->guard.t_prev_ns; /* before the guard moves on */
    qf_fx_quat q;
    qf_fx_pos p;
    qf_status st = qf_fx_guard_admit(&f->guard, in, &q, &p);
    if (st > QF_RESET_GAP) { /* QF_REJECT_*: the previous output */
        *out = f->last;
        return st;
    }
    if (st != QF_OK) { /* start (QF_WARMUP) or QF_RESET_*: warm-up length 1 */
        restart(f, q, p);
        *out = f->last;
        return st == QF_WARMUP ? QF_OK : st;
    }
    /* the guard admits only t > t_prev: dt >= 1 ns; unsigned difference,
     * no overflow for any pair of int64 timestamps */
    const qfi_fx_uf dt = qfi_fx_uf_make((uint64_t)in->t_ns - (uint64_t)t_prev, 0);
    /* 1/dt in 1/s: 1e9 / dt_ns (the one reciprocal of dt per step) */
    const qfi_fx_uf inv_ns = qfi_fx_uf_recip(dt);
    const qfi_fx_uf giga = {4000000000u, -2}; /* 1e9 = 4e9 2^-2, normalised */
    const qfi_fx_uf per_s = qfi_fx_uf_mul(inv_ns, giga);
    const qfi_fx_uf two_per_s = {per_s.m, per_s.e + 1};
    const qfi_fx_uf none = {0, 0};
    const int32_t g_d = one_minus_alpha(dt, uf(f->k_d), none, none);

    /* one log serves the velocity and the slerp: the half-angle lag */
    const qf_fx_vec3 half = qfi_fx_log(qfi_fx_between_unit(f->last.q, q));
    /* ω = 2 log(q̂⁻¹ q)/dt in Q28 rad/s (|half| <= π/2 in Q3.28) */
    const int64_t omega[3] = {qfi_fx_uf_scale(half.x, two_per_s, OMEGA_LIMIT_Q28),
                              qfi_fx_uf_scale(half.y, two_per_s, OMEGA_LIMIT_Q28),
                              qfi_fx_uf_scale(half.z, two_per_s, OMEGA_LIMIT_Q28)};
    smooth3(f->omega_hat, omega, g_d);
    const qfi_fx_uf speed = qfi_fx_uf_norm3(f->omega_hat, 28);
    const int32_t alpha = QF_FX_ONE - one_minus_alpha(dt, uf(f->k_min), uf(f->k_beta), speed);
    /* slerp(q̂, q, alpha) = q̂ exp(alpha log(q̂⁻¹ q)), renormalised so the
     * products' rounding cannot drift q̂ off the unit sphere. The product
     * is the exact one (int64 sums, rounded once), not the split-product
     * kernel: q̂ integrates it with weight 1 - alpha, and at rest, where the
     * operands barely change from step to step, the split product's
     * dropped low-half terms (up to 5 ulp) act as a bias that adds up to
     * about 1/alpha times itself (measured on a resting recording,
     * min_cutoff 0.05 Hz: 8.7e-5 degrees against the float64 reference,
     * 8.5e-6 with the exact product) */
    const qf_fx_vec3 step = {(int32_t)((qfi_fx_mul64(half.x, alpha) + (1 << 29)) >> 30),
                             (int32_t)((qfi_fx_mul64(half.y, alpha) + (1 << 29)) >> 30),
                             (int32_t)((qfi_fx_mul64(half.z, alpha) + (1 << 29)) >> 30)};
    const qf_fx_quat moved = qf_fx_quat_mul(f->last.q, qfi_fx_exp(step));
    const uint64_t n2 = qfi_fx_norm2_q58(moved); /* 1 within a few ulp: never degenerate */
    if (n2 >= QFI_FX_MIN_NORM2_Q58) f->last.q = qfi_fx_scale_unit(moved, n2);
    if (f->guard.has_position) step_position(f, p, dt, per_s, g_d);
    *out = f->last;
    return QF_OK;
}

qf_status qf_fx_oneeuro_set(qf_fx_oneeuro_settings *s, const char *key, const char *value)
{
    return qf_oneeuro_set(s, key, value);
}
