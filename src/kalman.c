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
#include "guard_inline.h"
#include "kalman_plan.h"
#include "lane4.h"

/* Positions run in four lanes where that is one SIMD register; elsewhere
 * the fourth (z = 0, its states stay 0 for ever) is left out. */
#define POSITION_LANES (QFI_LANE4_SIMD ? 4 : 3)

#define QF_KALMAN_MIN_NORM2 1e-12f

const qf_kalman_settings qf_kalman_defaults = {QF_KALMAN_CV, 1e-3f, 1e-1f, 0.0f,
                                               QF_GUARD_DEFAULTS_INIT};

qf_status qf_kalman_init(qf_kalman *f, const qf_kalman_settings *settings)
{
    if (!f) return QF_ERR_NULL;
    const qf_kalman_settings *s = settings ? settings : &qf_kalman_defaults;
    if (!qfi_kalman_settings_valid(s)) return QF_ERR_PARAM;
    qf_status st = qf_guard_init(&f->guard, &s->guard);
    if (st != QF_OK) return st;
    f->settings = *s;
    f->tau_v = s->tau;
    /* A^tau first row for the eq. 4.4 integrator: (1, tau, tau(tau-1)/2) */
    f->tau_a = s->model == QF_KALMAN_CA ? 0.5f * s->tau * (s->tau - 1.0f) : 0.0f;
    qf_kalman_reset(f);
    return QF_OK;
}

/* x = (q, 0, 0), P1 = measure·I */
static void restart_orientation(qf_kalman *f, qf_quat q)
{
    qfi_kalman_covariance_start(f->P, f->settings.model, f->settings.measure);
    f->xq[0] = q.w;
    f->xq[1] = q.x;
    f->xq[2] = q.y;
    f->xq[3] = q.z;
    for (int c = 0; c < 4; c++)
        f->xv[c] = f->xa[c] = 0.0f;
}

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
    qf_guard_reset(&f->guard);
    restart_orientation(f, QF_QUAT_IDENTITY);
    for (int c = 0; c < 3; c++)
        f->pq[c] = f->pv[c] = f->pa[c] = 0.0f;
    f->pos_started = 0;
    f->last.q = QF_QUAT_IDENTITY;
    f->last.p = qfi_vec3(0.0f, 0.0f, 0.0f);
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

static inline void update_position(qf_kalman *f, qf_vec3 p, const float k[3], int ca)
{
    const float z[4] = {p.x, p.y, p.z, 0.0f};
    float out[4];
    if (ca)
        update_states(f->pq, f->pv, f->pa, z, k, 1, f->tau_v, f->tau_a, out, POSITION_LANES);
    else
        update_states(f->pq, f->pv, f->pa, z, k, 0, f->tau_v, 0.0f, out, POSITION_LANES);
    if (!(fabsf(out[0]) <= FLT_MAX && fabsf(out[1]) <= FLT_MAX && fabsf(out[2]) <= FLT_MAX)) {
        restart_position(f, p);
        f->last.p = p;
        return;
    }
    f->last.p = qfi_vec3(out[0], out[1], out[2]);
}

qf_status qf_kalman_step(qf_kalman *f, const qf_sample *in, qf_pose *out)
{
    if (!f || !in || !out) return QF_ERR_NULL;
    qf_sample x;
    qf_status st = qfi_guard_admit(&f->guard, in, &x.q, &x.p);
    if (st > QF_RESET_GAP) { /* QF_REJECT_* or QF_ERR_* (stable values, types.h) */
        *out = f->last;
        return st;
    }
    if (st != QF_OK) { /* start or reset: x = (q_s, 0, 0), no update */
        restart_orientation(f, x.q);
        f->pos_started = 0;
        if (f->guard.has_position) restart_position(f, x.p);
        f->last.q = x.q;
        f->last.p = x.p;
        *out = f->last;
        return st == QF_WARMUP ? QF_OK : st; /* warm-up length 1 */
    }
    const int ca = f->settings.model == QF_KALMAN_CA;
    float k[3];
    if (ca)
        qfi_kalman_covariance_ca(f->P, f->settings.process, f->settings.measure, k);
    else
        qfi_kalman_covariance_cv(f->P, f->settings.process, f->settings.measure, k);
    const float z[4] = {x.q.w, x.q.x, x.q.y, x.q.z};
    float o[4];
    if (ca)
        update_states(f->xq, f->xv, f->xa, z, k, 1, f->tau_v, f->tau_a, o, 4);
    else
        update_states(f->xq, f->xv, f->xa, z, k, 0, f->tau_v, 0.0f, o, 4);
    const qf_quat qo = qfi_quat(o[0], o[1], o[2], o[3]);
    const float n2 = qfi_dot(qo, qo);
    f->last.q = n2 >= QF_KALMAN_MIN_NORM2 ? qfi_scale(qo, 1.0f / sqrtf(n2)) : x.q;
    if (!f->guard.has_position) {
        f->last.p = x.p;
    } else if (!f->pos_started) { /* first position since the (re)start */
        restart_position(f, x.p);
        f->last.p = x.p;
    } else {
        update_position(f, x.p, k, ca);
    }
    *out = f->last;
    return QF_OK;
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
        if (qfp_eq(value, "cv"))
            s->model = QF_KALMAN_CV;
        else if (qfp_eq(value, "ca"))
            s->model = QF_KALMAN_CA;
        else
            return QF_ERR_PARAM;
        return QF_OK;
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
