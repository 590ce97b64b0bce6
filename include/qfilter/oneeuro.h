/* SPDX-License-Identifier: MIT */
/*
 * The 1€ filter (Casiez, Roussel, Vogel, CHI 2012) on SO(3): the adaptive
 * low-pass filter VR runtimes ship, here as the baseline the thesis filters
 * are compared with. Semantics: docs/filters.md, "1€ filter on SO(3)".
 *
 * Per accepted sample, dt = (t_i - t_{i-1}) s and alpha(f) = 1/(1 + 1/(2π f dt)):
 *     ω   = 2 log(q̂⁻¹ q_i) / dt          angular velocity (full angle, rad/s)
 *                                        from the previous FILTERED value
 *     ω̂  ← ω̂ + alpha(d_cutoff)(ω − ω̂)   smoothed velocity
 *     f_c = min_cutoff + beta |ω̂|        faster motion -> higher cutoff, less lag
 *     q̂  ← q̂ exp(alpha(f_c) log(q̂⁻¹ q_i))   slerp towards the sample
 * Positions run the linear 1€ with the same d_cutoff and min_cutoff and
 * their own speed coefficient beta_position. For a rotation about a fixed
 * axis this is exactly the scalar 1€ filter on the rotation angle.
 *
 * The guard rejects repeated or backward timestamps before dt is formed, so
 * dt > 0 always: the NaN-for-ever failure of quaternion 1€ filters after one
 * repeated timestamp (dt = 0 -> ω = 0/0) cannot happen here.
 *
 * Keys for qf_oneeuro_set():
 *   min_cutoff=HZ      > 0, cutoff at rest (jitter vs lag when slow)
 *   beta=S_PER_RAD     >= 0, cutoff increase per rad/s of angular speed
 *   d_cutoff=HZ        > 0, cutoff of the velocity estimate
 *   beta_position=S_PER_M  >= 0, cutoff increase per m/s of linear speed
 * Warm-up length 1: every accepted sample after the start is QF_OK.
 */
#ifndef QFILTER_ONEEURO_H
#define QFILTER_ONEEURO_H

#include "qfilter/guard.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct qf_oneeuro_settings {
    float min_cutoff_hz; /* cutoff at rest, Hz, > 0 */
    float beta;          /* s/rad, >= 0 */
    float d_cutoff_hz;   /* cutoff of the velocity low-pass, Hz, > 0 */
    float beta_position; /* s/m, >= 0 */
    qf_guard_settings guard;
} qf_oneeuro_settings;

/* min_cutoff 1 Hz, beta 30 s/rad, d_cutoff 1 Hz, beta_position 500 s/m:
 * the lowest RMS error on recorded 120 Hz head motion with 0.5° / 1 mm
 * tracker noise (measurements in src/oneeuro.c). */
extern const qf_oneeuro_settings qf_oneeuro_defaults;

typedef struct qf_oneeuro {
    qf_guard guard;
    float min_cutoff_hz, beta, d_cutoff_hz, beta_position; /* validated settings */
    int position_live; /* p_hat/v_hat hold a position track since the (re)start */
    qf_quat q_hat;     /* filtered orientation (the output) */
    qf_vec3 omega_hat; /* smoothed angular velocity, rad/s, body frame */
    qf_vec3 p_hat;     /* filtered position (the output) */
    qf_vec3 v_hat;     /* smoothed linear velocity, m/s */
} qf_oneeuro;

qf_status qf_oneeuro_init(qf_oneeuro *f, const qf_oneeuro_settings *settings);
void qf_oneeuro_reset(qf_oneeuro *f);
qf_status qf_oneeuro_step(qf_oneeuro *f, const qf_sample *in, qf_pose *out);
/* Keys: min_cutoff, beta, d_cutoff, beta_position (see above). */
qf_status qf_oneeuro_set(qf_oneeuro_settings *s, const char *key, const char *value);

#ifdef __cplusplus
}
#endif
#endif
