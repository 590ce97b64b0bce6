/* SPDX-License-Identifier: MIT */
/*
 * Linear Kalman filter on quaternion components, thesis §4.3.3 (eq. 4.3–4.6)
 * and §5.2.3; semantics in docs/filters.md.
 *
 * Full filter: state x = (q, v[, a]) with 4 components each, transition A of
 * eq. 4.4 as printed (q <- q + v, v <- v + a, a <- a: the unit-step
 * integrator, no 1/2 on a), H = [I4 0 (0)], Q = process·I, R = measure·I,
 * P0 = measure·I, x0 = (q_s, 0, 0), no update on the start sample, then per
 * sample the standard predict and update
 *     x <- A x,  P <- A P A^T + Q
 *     K = P H^T (H P H^T + R)^-1,  x <- x + K (z - H x),  P <- (I - K H) P.
 *
 * Shared covariance: order the states by component, x = (q_w, v_w, a_w,
 * q_x, ...). Then A = I4 (x) A1, H = I4 (x) e0^T, Q = I4 (x) process·I,
 * R = I4 (x) measure, P0 = I4 (x) measure·I, with A1 the per-component
 * 2x2 / 3x3 transition. Every step maps block-diagonal P = I4 (x) P1 to
 * block-diagonal P, with the same recursion on P1 for all four blocks:
 *     P1 <- A1 P1 A1^T + process·I,  s = P1_00 + measure,  k = P1 e0 / s,
 *     P1 <- P1 - k (P1 e0)^T
 * and K = I4 (x) k. So one 2x2 (cv) or 3x3 (ca) symmetric block and the
 * gain k serve the four quaternion components, and the three position
 * components too (docs/filters.md: "Positions: same gains"; a position
 * stream that starts later starts at (p, 0, 0) under the current gains).
 * P1 is data-independent; it still runs per sample so a reset restarts it.
 *
 * Output: normalise(x_q + tau x_v + tau(tau-1)/2 x_a), the model's own
 * tau-step prediction (A^tau applied to (q, v, a), first row); if its norm
 * is below 1e-6 the input q is emitted. A position output that overflows
 * float restarts the position states on the input position, so no state is
 * left non-finite.
 */
#include "qfilter/kalman.h"

#include <float.h>

#include "parse.h"
#include "family.h"
#include "guard_inline.h"
#include "kalman_plan.h"
#include "lane4.h"

const qf_kalman_settings qf_kalman_defaults = {QFI_KALMAN_DEFAULTS};

qf_status qf_kalman_init(qf_kalman *f, const qf_kalman_settings *settings)
{
    const qf_kalman_settings *s = settings ? settings : &qf_kalman_defaults;
    const qf_status st = QFI_FAMILY_INIT(f, s, qfi_kalman_settings_valid(s), qf_guard_init);
    if (st != QF_OK) return st;
    f->tau_v = s->tau;
    /* A^tau first row for the eq. 4.4 integrator: (1, tau, tau(tau-1)/2) */
    f->tau_a = s->model == QF_KALMAN_CA ? 0.5f * s->tau * (s->tau - 1.0f) : 0.0f;
    qf_kalman_reset(f);
    return QF_OK;
}

/* start or reset: x = (q, 0, 0), P1 = measure·I, no update; the positions
 * not started */
static void restart(qf_kalman *f, const qf_quat *q)
{
    qfi_kalman_covariance_start(f->P, f->settings.model, f->settings.measure);
    f->xq[0] = q->w;
    f->xq[1] = q->x;
    f->xq[2] = q->y;
    f->xq[3] = q->z;
    for (int c = 0; c < 4; c++)
        f->xv[c] = f->xa[c] = 0.0f;
    f->pos_started = 0;
}

/* a position stream starts at (p, 0, 0) under the current covariance */
static void restart_position(qf_kalman *f, qf_vec3 p)
{
    f->pq[0] = p.x;
    f->pq[1] = p.y;
    f->pq[2] = p.z;
    for (int c = 0; c < 3; c++)
        f->pv[c] = f->pa[c] = 0.0f;
    f->pos_started = 1;
}

void qf_kalman_reset(qf_kalman *f)
{
    if (!f) return;
    QFI_FAMILY_RESET_STATES(f, qf_guard_reset, QF_QUAT_IDENTITY, qfi_vec3(0.0f, 0.0f, 0.0f),
                            restart, restart_position);
}

/* predict (A of eq. 4.4) and update four components (w,x,y,z or x,y,z,0)
 * with gain k, then the tau prediction of each into out */
static inline void update_states(float xq[4], float xv[4], float xa[4], const float z[4],
                                 const float k[3], int ca, float tau_v, float tau_a, float out[4],
                                 int lanes)
{
    for (int c = 0; c < lanes; c++) {
        const float q = xq[c] + xv[c];
        const float v = ca ? xv[c] + xa[c] : xv[c];
        const float e = z[c] - q;
        xq[c] = q + k[0] * e;
        xv[c] = v + k[1] * e;
        out[c] = xq[c] + tau_v * xv[c];
        if (ca) {
            xa[c] += k[2] * e;
            out[c] += tau_a * xa[c];
        }
    }
}

/* a steady position with the step's gain k: sets f->last.p */
static inline void update_position(qf_kalman *f, qf_vec3 p, const qfi_family_scratch *g)
{
    const float *k = g->k;
    const float z[4] = {p.x, p.y, p.z, 0.0f};
    float out[4];
    if (f->settings.model == QF_KALMAN_CA)
        update_states(f->pq, f->pv, f->pa, z, k, 1, f->tau_v, f->tau_a, out, QFI_POSITION_LANES);
    else
        update_states(f->pq, f->pv, f->pa, z, k, 0, f->tau_v, 0.0f, out, QFI_POSITION_LANES);
    if (!(fabsf(out[0]) <= FLT_MAX && fabsf(out[1]) <= FLT_MAX && fabsf(out[2]) <= FLT_MAX)) {
        restart_position(f, p);
        f->last.p = p;
        return;
    }
    f->last.p = qfi_vec3(out[0], out[1], out[2]);
}

/* a steady sample: the covariance step gives the gain k (kept for the
 * positions), then predict, update and the tau prediction, normalised */
static inline void kernel(qf_kalman *f, const qf_quat *q, qfi_family_scratch *g)
{
    /* g->k is written here (the covariance step), then read */
    // cppcheck-suppress ctuuninitvar
    float *k = g->k;
    const int ca = f->settings.model == QF_KALMAN_CA;
    if (ca)
        qfi_kalman_covariance_ca(f->P, f->settings.process, f->settings.measure, k);
    else
        qfi_kalman_covariance_cv(f->P, f->settings.process, f->settings.measure, k);
    const float z[4] = {q->w, q->x, q->y, q->z};
    float o[4];
    if (ca)
        update_states(f->xq, f->xv, f->xa, z, k, 1, f->tau_v, f->tau_a, o, 4);
    else
        update_states(f->xq, f->xv, f->xa, z, k, 0, f->tau_v, 0.0f, o, 4);
    const qf_quat qo = qfi_quat(o[0], o[1], o[2], o[3]);
    const float n2 = qfi_dot(qo, qo);
    f->last.q = n2 >= QFI_MIN_NORM2 ? qfi_scale(qo, 1.0f / sqrtf(n2)) : *q;
}

qf_status qf_kalman_step(qf_kalman *f, const qf_sample *in, qf_pose *out)
{
    QFI_FAMILY_STEP(f, in, out, qfi_guard_admit, qf_quat, qf_vec3, restart, restart_position,
                    kernel, update_position);
}

static qf_status set_noise(const char *value, float *out)
{
    float v;
    if (qfp_float(value, &v) != QF_OK || !qfi_kalman_noise_valid(v)) return QF_ERR_PARAM;
    *out = v;
    return QF_OK;
}

qf_status qf_kalman_set(qf_kalman_settings *s, const char *key, const char *value)
{
    if (!s || !key || !value) return QF_ERR_NULL;
    if (qfp_eq(key, "model")) {
        static const char *const models[] = {"cv", "ca"}; /* qf_kalman_model's order */
        const int v = qfp_choice(value, models, 2);
        if (v >= 0) s->model = (qf_kalman_model)v;
        return v >= 0 ? QF_OK : QF_ERR_PARAM;
    }
    if (qfp_eq(key, "process")) return set_noise(value, &s->process);
    if (qfp_eq(key, "measure")) return set_noise(value, &s->measure);
    if (qfp_eq(key, "tau")) {
        float v;
        if (qfp_float(value, &v) != QF_OK || !(v >= 0.0f && v <= QFI_KALMAN_MAX_TAU))
            return QF_ERR_PARAM;
        s->tau = v;
        return QF_OK;
    }
    return QF_ERR_PARAM;
}
