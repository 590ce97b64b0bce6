/* SPDX-License-Identifier: MIT */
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
 * the sample `ahead` steps in the future, whatever beta.
 *
 * General form (explicit knots): K speed knots s_0 <= ... <= s_{K-1}
 * (degrees per sample), each with its own weights A^(j)_1..A^(j)_n. At speed
 * v the weights are the piecewise-linear interpolation between the adjacent
 * knots (hat functions phi_j(v), a partition of unity; constant beyond the
 * end knots), so the output is continuous in v (a repeated knot is a step):
 *     A_k(v) = sum_j phi_j(v) A^(j)_k.
 * This is the speed-adaptive oracle's structure (host_tools/qfilter/oracle.py)
 * with continuous instead of hard bands; qf-tune fits the weights of 4 knots
 * x 15 offsets from a rest and a motion capture without ground truth, within
 * 1 % of that oracle on head motion (docs/tuning.md §5).
 * The slow/fast keys above are the generator of the 2-knot case: knots
 * speed_lo, speed_hi with A^(0) = A_slow, A^(1) = A_fast (bit-identical
 * output). When `knots` is given, the explicit weights are used and the
 * slow/fast/ahead keys are ignored. The speed may skip the newest L samples
 * (speed_lag=L): v = 2|log(q_{i-L}^-1 q_{i-L-M})|/M, independent of the
 * newest sample's noise for L >= 1 (what qf-tune's truth-free fit at
 * look-ahead 0 needs, docs/tuning.md §5). Cost: n logs (n + 1 with L >= 1)
 * and 2n multiply-adds per step, n <= QF_ADAPTIVE_MAX_TAPS, plus K - 2
 * comparisons to find the segment.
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
 *   speed_lag=L       newest samples the speed skips, 0..n - M (default 0)
 *   knots=s0,s1,...   1..QF_ADAPTIVE_MAX_KNOTS speeds (degrees per sample,
 *                     non-decreasing, in [0, 180]); selects the explicit form
 *                     (from the generator form: the kernels are dropped)
 *   weights0=A1,A2,.. the weights of knot 0 (likewise weights1, ..., up to
 *                     knot K - 1; only after knots=): A_1..A_n on x_1..x_n,
 *                     i.e. newest-but-one sample first (the opposite order of
 *                     the slow/fast kernels); every knot's set the same length
 *                     n <= QF_ADAPTIVE_MAX_KNOT_TAPS, finite, sum |A_k| <=
 *                     QF_ADAPTIVE_MAX_ABS_WEIGHT
 *   form=direct       how the offsets are computed (default direct): direct
 *   form=incremental  recomputes x_k = log(q_i^-1 q_{i-k}) for every k (n
 *                     products and logs a step); incremental writes them
 *                     through the consecutive displacements
 *                     w_j = log(q_{j-1}^-1 q_j), computed once each:
 *                     x_k ~ -(w_i + w_{i-1} + ... + w_{i-k+1}) (exact about a
 *                     fixed axis; the difference is the second-order
 *                     commutator terms). With B_j = -sum_{k>j} A_k (the
 *                     weights in the displacement basis, computed per knot at
 *                     init) the step is
 *                         out = q_i exp( sum_{j=0}^{n-1} B_j(v) w_{i-j} ),
 *                     the speed v = 2|w_{i-L} + ... + w_{i-L-M+1}|/M, and the
 *                     positions p_i + sum_j B_j(v) (p_{i-j} - p_{i-j-1}): one
 *                     product, one log, one n-term sum, one exp and one
 *                     product a step (spfir's shape, eq. 3.10-3.12, with a
 *                     speed-dependent mask). The weights keys are the same
 *                     A_1..A_n in both forms.
 * The kernel keys (slow, fast, *_ramp, *_binomial) are QF_ERR_PARAM in the
 * explicit form: the forms share their storage (qf_adaptive_coefficients).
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
/* speed knots of the explicit form: 4 is what qf-tune fits */
#define QF_ADAPTIVE_MAX_KNOTS 4
/* offsets per weight set of the explicit form: the sets fill the storage of
 * the two kernels (2 x QF_ADAPTIVE_MAX_TAPS floats, 16 with QF_MAX_TAPS 33) */
#define QF_ADAPTIVE_MAX_KNOT_TAPS (2 * QF_ADAPTIVE_MAX_TAPS / QF_ADAPTIVE_MAX_KNOTS)
/* Bound on sum_k |A^(j)_k| of explicit weights: it admits every straight-line
 * extrapolation the generator can make (the shortest line read 64 samples
 * ahead has sum |A| = 2*64 + 1 = 129) and keeps the float32 rounding of the
 * offset sum_k A_k x_k (|x_k| <= pi/2) below 256 * 1.6 * 6e-8 = 2.5e-5 rad. */
#define QF_ADAPTIVE_MAX_ABS_WEIGHT 256.0f

/* The two forms share their coefficient storage (the settings live in every
 * qf_config, which the 16 KB-RAM Cortex-M0+ target holds): the generator's
 * two kernels, or up to QF_ADAPTIVE_MAX_KNOTS weight sets of at most
 * QF_ADAPTIVE_MAX_KNOT_TAPS offsets each. knot_count says which is live. */
typedef union qf_adaptive_coefficients {
    struct {
        float slow[QF_ADAPTIVE_MAX_TAPS]; /* oldest first, non-zero finite sum */
        float fast[QF_ADAPTIVE_MAX_TAPS]; /* oldest first, non-zero finite sum */
    } kernel;                             /* knot_count == 0 */
    float weights[QF_ADAPTIVE_MAX_KNOTS][QF_ADAPTIVE_MAX_KNOT_TAPS]; /* A_1..A_n at k - 1 */
} qf_adaptive_coefficients;

typedef struct qf_adaptive_settings {
    int slow_length, fast_length;             /* taps, 1..QF_ADAPTIVE_MAX_TAPS */
    qf_adaptive_coefficients coef;            /* kernels or explicit weights */
    float slow_ahead, fast_ahead;             /* look-ahead in samples, [0, 64] */
    float speed_lo_deg, speed_hi_deg;         /* degrees per sample */
    int speed_window;                         /* M, 1..n - speed_lag */
    int speed_lag;                            /* L, 0..n - M */
    int knot_count;                           /* 0: slow/fast generator; 1..MAX_KNOTS: explicit */
    float knots_deg[QF_ADAPTIVE_MAX_KNOTS];   /* degrees per sample, non-decreasing */
    int weight_length[QF_ADAPTIVE_MAX_KNOTS]; /* n of each set (0: not given) */
    int form;                                 /* QF_ADAPTIVE_DIRECT or QF_ADAPTIVE_INCREMENTAL */
    qf_guard_settings guard;
} qf_adaptive_settings;

#define QF_ADAPTIVE_DIRECT      0
#define QF_ADAPTIVE_INCREMENTAL 1

/* slow_ramp=16, fast_ramp=8, ahead 0, speed 0.2..1.5 deg/sample over 6 samples
 * (the tuned settings of 60 Hz head motion with 1° noise, docs/tuning.md). */
extern const qf_adaptive_settings qf_adaptive_defaults;

/* one entry of the incremental form's ring */
typedef struct qf_adaptive_delta {
    qf_vec3 omega; /* w_j = log(q_{j-1}^-1 q_j) */
    qf_vec3 dp;    /* p_j - p_{j-1} */
} qf_adaptive_delta;

typedef struct qf_adaptive {
    qf_guard guard;
    int n;                /* offsets per step (the longer kernel's length) */
    int window;           /* n + 1 samples */
    int head;             /* newest entry at head and head + window */
    int count;            /* accepted samples since (re)start, saturates at window */
    int position_started; /* the position ring holds real data (incremental: 1 + the
                           * displacements p_j - p_{j-1} since, at most n + 1) */
    int speed_window;
    int speed_lag;
    int knot_count;                             /* K >= 1 */
    float knot[QF_ADAPTIVE_MAX_KNOTS];          /* rad/sample, full angle */
    float knot_inv_span[QF_ADAPTIVE_MAX_KNOTS]; /* 1/(s_{j+1} - s_j), sample/rad; 0: a step */
    int form;                                   /* QF_ADAPTIVE_DIRECT / _INCREMENTAL */
    qf_pose last;                               /* previous output, repeated on rejection */
    union {
        /* direct: A^(j)_k at [j][k - 1] */
        float a[QF_ADAPTIVE_MAX_KNOTS][QF_ADAPTIVE_MAX_TAPS];
        /* incremental: for each segment s (one with a single knot) the pairs
         * (B^(s)_{n-1-m}, D^(s)_{n-1-m}) at [2 (s n + m)], window order (oldest
         * displacement first), D^(s) = B^(s+1) - B^(s) (B^(0) with one knot):
         * one load a tap for the blend */
        float pair[QF_ADAPTIVE_MAX_KNOTS * QF_ADAPTIVE_MAX_TAPS];
    } w;
    qf_quat prev_q; /* incremental: the previous accepted sample */
    qf_vec3 prev_p; /* incremental: its position */
    /* the history rings (each entry twice); one form's is live, so they share
     * their storage (the Cortex-M0+ target holds this state in 16 KB) */
    union {
        struct {
            qf_quat q[2 * QF_ADAPTIVE_WINDOW]; /* orientations, newest at head */
            qf_vec3 p[2 * QF_ADAPTIVE_WINDOW]; /* positions, likewise */
        } direct;
        struct {
            /* displacements w_j and p_j - p_{j-1} side by side, newest at head */
            qf_adaptive_delta d[2 * QF_ADAPTIVE_MAX_TAPS];
        } incremental;
    } ring;
} qf_adaptive;

qf_status qf_adaptive_init(qf_adaptive *f, const qf_adaptive_settings *settings);
void qf_adaptive_reset(qf_adaptive *f);
qf_status qf_adaptive_step(qf_adaptive *f, const qf_sample *in, qf_pose *out);
/* Keys above; QF_ERR_PARAM for unknown keys or bad values. */
qf_status qf_adaptive_set(qf_adaptive_settings *s, const char *key, const char *value);

/* Internal, shared with fx_adaptive: the settings validated as init does and
 * the weights A^(j)_k (at [j][k - 1], zero beyond n) with the knots in
 * degrees per sample, the window n and the knot count. */
qf_status qfi_adaptive_weights(const qf_adaptive_settings *s, int *n, int *knots,
                               float knot_deg[QF_ADAPTIVE_MAX_KNOTS],
                               float a[QF_ADAPTIVE_MAX_KNOTS][QF_ADAPTIVE_MAX_TAPS]);

#ifdef __cplusplus
}
#endif
#endif
