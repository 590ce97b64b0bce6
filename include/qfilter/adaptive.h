/*
 * Speed-adaptive causal tangent-space filter (beyond the thesis; measured in
 * docs/tuning.md). Two causal Lee–Shin-style kernels (eq. 3.10–3.12, expanded
 * about the newest sample): a long "slow" one for plateaus, where §4.1 says
 * accuracy matters most, and a short "fast" one for quick turns. Each kernel
 * c (by age k, c_0 the newest) is turned into a local straight-line fit of
 * the offsets x_k = log(q_i^-1 q_{i-k}) (weighted least squares with weights
 * c_k, §4.3.2's constant-velocity model) read at `ahead` samples in the
 * future:
 *     A_k = c_k (1 - (ahead + D)(k - D)/V),  D = sum k c_k,  V = sum c_k (k - D)^2
 * (V = 0, a single tap, gives A_k = c_k: no extrapolation). The recent speed
 * v = 2|x_M|/M (degrees per sample over the last M = speed_window samples)
 * blends the two: beta = clamp((v - speed_lo)/(speed_hi - speed_lo), 0, 1),
 *     out = q_i exp( sum_{k=1}^{n} ((1 - beta) A_slow,k + beta A_fast,k) x_k )
 * with n the longer kernel's length (window n + 1 samples, warm-up W = n + 1).
 * Positions: p_i + sum_k A_k (p_{i-k} - p_i) with the same blended weights.
 * Under constant angular velocity about a fixed axis the output is exactly
 * the sample `ahead` steps in the future, whatever beta. Cost: n logs and
 * 2n multiply-adds per step, n <= QF_ADAPTIVE_MAX_TAPS.
 *
 * Settings keys (qf_adaptive_set):
 *   slow=a,b,c,...    slow kernel, oldest first, 1..QF_ADAPTIVE_MAX_TAPS taps
 *   fast=a,b,...      fast kernel, likewise (scaled to sum 1 at init)
 *   slow_ramp=N       slow kernel 1,2,..,N (newest heaviest), likewise fast_ramp
 *   slow_binomial=K   slow kernel binomial of order K, likewise fast_binomial
 *   slow_ahead=TAU    look-ahead of the slow set, samples in [0, 64]; likewise
 *   fast_ahead=TAU    fast_ahead; ahead=TAU sets both
 *   speed_lo=DEG      speeds (degrees per sample, 0 <= lo <= hi <= 180) at
 *   speed_hi=DEG      which the blend leaves the slow set / reaches the fast set
 *   speed_window=M    samples over which the speed is measured, 1..n
 */
#ifndef QFILTER_ADAPTIVE_H
#define QFILTER_ADAPTIVE_H

#include "qfilter/guard.h"

#ifdef __cplusplus
extern "C" {
#endif

/* the window is n + 1 samples, so it fits the library's QF_MAX_TAPS */
#define QF_ADAPTIVE_MAX_TAPS (QF_MAX_TAPS - 1)
#define QF_ADAPTIVE_WINDOW   QF_MAX_TAPS

typedef struct qf_adaptive_settings {
    int slow_length, fast_length;     /* taps, 1..QF_ADAPTIVE_MAX_TAPS */
    float slow[QF_ADAPTIVE_MAX_TAPS]; /* oldest first, non-zero finite sum */
    float fast[QF_ADAPTIVE_MAX_TAPS]; /* oldest first, non-zero finite sum */
    float slow_ahead, fast_ahead;     /* look-ahead in samples, [0, 64] */
    float speed_lo_deg, speed_hi_deg; /* degrees per sample */
    int speed_window;                 /* M, 1..max(slow_length, fast_length) */
    qf_guard_settings guard;
} qf_adaptive_settings;

/* slow_ramp=16, fast_ramp=8, ahead 0, speed 0.2..1.5 deg/sample over 6 samples
 * (the tuned settings of 60 Hz head motion with 1° noise, docs/tuning.md). */
extern const qf_adaptive_settings qf_adaptive_defaults;

typedef struct qf_adaptive {
    qf_guard guard;
    int n;                /* offsets per step (the longer kernel's length) */
    int window;           /* n + 1 samples */
    int head;             /* newest entry at head and head + window */
    int count;            /* accepted samples since (re)start, saturates at window */
    int position_started; /* the position ring holds real data */
    int speed_window;
    float speed_lo;                     /* rad/sample, full angle */
    float speed_inv_span;               /* 1/(hi - lo) in sample/rad; 0: a step at lo */
    qf_pose last;                       /* previous output, repeated on rejection */
    float a_slow[QF_ADAPTIVE_MAX_TAPS]; /* A_k, k = 1..n at index k - 1 */
    float a_fast[QF_ADAPTIVE_MAX_TAPS];
    qf_quat q[2 * QF_ADAPTIVE_WINDOW]; /* orientation ring, each entry twice */
    qf_vec3 p[2 * QF_ADAPTIVE_WINDOW]; /* position ring, likewise */
} qf_adaptive;

qf_status qf_adaptive_init(qf_adaptive *f, const qf_adaptive_settings *settings);
void qf_adaptive_reset(qf_adaptive *f);
qf_status qf_adaptive_step(qf_adaptive *f, const qf_sample *in, qf_pose *out);
/* Keys above; QF_ERR_PARAM for unknown keys or bad values. */
qf_status qf_adaptive_set(qf_adaptive_settings *s, const char *key, const char *value);

#ifdef __cplusplus
}
#endif
#endif
