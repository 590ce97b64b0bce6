/* SPDX-License-Identifier: MIT */
#include "qfilter/fx_kalman.h"

#include <math.h>
#include <string.h>

#include "family.h"
#include "fx_inline.h"
#include "kalman_plan.h"

const qf_fx_kalman_settings qf_fx_kalman_defaults = {QFI_KALMAN_DEFAULTS};

qf_status qf_fx_kalman_init(qf_fx_kalman *f, const qf_fx_kalman_settings *settings)
{
    const qf_kalman_settings *s = settings ? settings : &qf_fx_kalman_defaults;
    const qf_status st = QFI_FAMILY_INIT(f, s, qfi_kalman_settings_valid(s), qf_fx_guard_init);
    if (st != QF_OK) return st;
    f->tau_v_q24 = (int32_t)lrint((double)s->tau * 16777216.0);
    f->tau_a_q14 = s->model == QF_KALMAN_CA
                       ? (int32_t)lrint(0.5 * (double)s->tau * ((double)s->tau - 1.0) * 16384.0)
                       : 0;
    qf_fx_kalman_reset(f);
    return QF_OK;
}

/* start or reset: x = (q, 0, 0), the covariance restarted; the positions
 * not started */
static void restart(qf_fx_kalman *f, const qf_fx_quat *q)
{
    qfi_kalman_covariance_start(f->P, f->settings.model, f->settings.measure);
    for (int i = 0; i < 6; i++)
        f->P_before[i] = -1.0f; /* no covariance is negative: matches nothing */
    f->converged = 0;
    f->k[0] = f->k[1] = f->k[2] = 0;
    f->xq[0] = q->w;
    f->xq[1] = q->x;
    f->xq[2] = q->y;
    f->xq[3] = q->z;
    for (int c = 0; c < 4; c++)
        f->xv[c] = f->xa[c] = 0;
    f->pos_started = 0;
}

static void restart_position(qf_fx_kalman *f, qf_fx_pos p)
{
    f->pq[0] = (int64_t)p.x * 64; /* Q20 -> Q26 */
    f->pq[1] = (int64_t)p.y * 64;
    f->pq[2] = (int64_t)p.z * 64;
    for (int c = 0; c < 3; c++)
        f->pv[c] = f->pa[c] = 0;
    f->pos_started = 1;
}

void qf_fx_kalman_reset(qf_fx_kalman *f)
{
    if (!f) return;
    QFI_FAMILY_RESET_STATES(f, qf_fx_guard_reset, QF_FX_QUAT_IDENTITY, qfi_fx_pos(0, 0, 0), restart,
                            restart_position);
}

static int32_t gain_q30(float k)
{
    const float c = k > 1.999f ? 1.999f : k < -1.999f ? -1.999f : k;
    return (int32_t)lrintf(c * 1073741824.0f);
}

/* Bit-identical blocks, compared as integers: float comparisons would be
 * library calls on FPU-less cores. */
static int same_block(const float *a, const float *b)
{
    uint32_t ua[6], ub[6];
    memcpy(ua, a, sizeof ua);
    memcpy(ub, b, sizeof ub);
    uint32_t diff = 0;
    for (int i = 0; i < 6; i++)
        diff |= ua[i] ^ ub[i];
    return diff == 0;
}

/* The float filter's covariance step (kalman_plan.h), so the gains are
 * bit-identical to kalman.c's; stops once P has converged. */
static void covariance_step(qf_fx_kalman *f)
{
    if (f->converged) return;
    float *P = f->P;
    const float process = f->settings.process, measure = f->settings.measure;
    float old[6];
    memcpy(old, P, sizeof old);
    float k[3];
    if (f->settings.model == QF_KALMAN_CA)
        qfi_kalman_covariance_ca(P, process, measure, k);
    else
        qfi_kalman_covariance_cv(P, process, measure, k);
    for (int i = 0; i < 3; i++)
        f->k[i] = gain_q30(k[i]);
    /* the recursion is deterministic: a P seen one or two steps before
     * repeats for ever (a fixed point or a 2-cycle of last-bit flips) */
    if (same_block(old, P) || same_block(f->P_before, P)) f->converged = 1;
    memcpy(f->P_before, old, sizeof old);
}

/* predict (eq. 4.4) and update n components, then the tau prediction */
static void update_states(const qf_fx_kalman *f, int32_t *xq, int32_t *xv, int32_t *xa,
                          const int32_t *z, int n, int64_t *out)
{
    const int ca = f->settings.model == QF_KALMAN_CA;
    for (int c = 0; c < n; c++) {
        const int64_t q = (int64_t)xq[c] + xv[c];
        const int64_t v = ca ? (int64_t)xv[c] + xa[c] : xv[c];
        const int32_t e = qfi_fx_sat32(z[c] - q);
        xq[c] = qfi_fx_sat32(q + ((qfi_fx_mul64(f->k[0], e)) >> 30));
        xv[c] = qfi_fx_sat32(v + ((qfi_fx_mul64(f->k[1], e)) >> 30));
        out[c] = (int64_t)xq[c] + ((qfi_fx_mul64(f->tau_v_q24, xv[c])) >> 24);
        if (ca) {
            xa[c] = qfi_fx_sat32(xa[c] + ((qfi_fx_mul64(f->k[2], e)) >> 30));
            out[c] += (qfi_fx_mul64(f->tau_a_q14, xa[c])) >> 14;
        }
    }
}

/* +-1024 m (per sample, per sample^2) in Q26 */
#define POS_RATE_MAX ((int64_t)1 << 36)

static int64_t clamp_rate(int64_t v)
{
    return v > POS_RATE_MAX ? POS_RATE_MAX : v < -POS_RATE_MAX ? -POS_RATE_MAX : v;
}

/* a steady position: the position states (Q26), same predict, update and
 * tau prediction, into f->last.p; an output beyond Q11.20 restarts them
 * there */
static void update_position(qf_fx_kalman *f, qf_fx_pos p, const qfi_family_scratch *k)
{
    (void)k; /* the gains are f->k */
    const int ca = f->settings.model == QF_KALMAN_CA;
    const int32_t z[3] = {p.x, p.y, p.z};
    int64_t o[3];
    for (int c = 0; c < 3; c++) {
        const int64_t q = f->pq[c] + f->pv[c];
        const int64_t v = ca ? f->pv[c] + f->pa[c] : f->pv[c];
        const int32_t e = qfi_fx_sat32((int64_t)z[c] * 64 - q); /* +-32 m */
        f->pq[c] = q + ((qfi_fx_mul64(f->k[0], e)) >> 30);
        f->pv[c] = clamp_rate(v + ((qfi_fx_mul64(f->k[1], e)) >> 30));
        o[c] = (f->pq[c] >> 6) + (((f->pv[c] >> 6) * f->tau_v_q24) >> 24);
        if (ca) {
            f->pa[c] = clamp_rate(f->pa[c] + ((qfi_fx_mul64(f->k[2], e)) >> 30));
            o[c] += ((f->pa[c] >> 6) * f->tau_a_q14) >> 14;
        }
    }
    for (int c = 0; c < 3; c++) {
        if (o[c] > INT32_MAX || o[c] < INT32_MIN) {
            restart_position(f, p);
            f->last.p = p;
            return;
        }
    }
    f->last.p = qfi_fx_pos((int32_t)o[0], (int32_t)o[1], (int32_t)o[2]);
}

/* a steady sample: the gains (until P converged), then predict, update and
 * the tau prediction, normalised */
static void kernel(qf_fx_kalman *f, const qf_fx_quat *q, qfi_family_scratch *k)
{
    (void)k; /* the gains are kept in f->k */
    covariance_step(f);
    const int32_t z[4] = {q->w, q->x, q->y, q->z};
    int64_t o[4];
    update_states(f, f->xq, f->xv, f->xa, z, 4, o);
    if (!qfi_fx_normalise64(o, &f->last.q)) f->last.q = *q;
}

qf_status qf_fx_kalman_step(qf_fx_kalman *f, const qf_fx_sample *in, qf_fx_pose *out)
{
    QFI_FAMILY_STEP(f, in, out, qf_fx_guard_admit, qf_fx_quat, qf_fx_pos, restart, restart_position,
                    kernel, update_position);
}

qf_status qf_fx_kalman_set(qf_fx_kalman_settings *s, const char *key, const char *value)
{
    return qf_kalman_set(s, key, value);
}
