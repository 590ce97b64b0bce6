/* SPDX-License-Identifier: MIT */
#include "qfilter/fx_adaptive.h"

#include <math.h>

#define QFI_ADAPTIVE_FIXED_POINT
#include "adaptive_scaffold.h" /* the step scaffold, shared with adaptive.c */
#include "fx_inline.h"

#define QFI_FX_B_ONE   134217728.0 /* 1.0 in Q4.27 */
#define QFI_FX_U_ONE   33554432.0  /* 1.0 rad in Q6.25 */
#define QFI_FX_B_MAX   7.99        /* |B| < 8: |D| < 16 fits Q4.27 */
#define QFI_FX_B_SUM   15.9        /* sum |B|: the int64 sums fit (header) */
#define QFI_FX_B_SUM32 9.9         /* sum |B|: the tangent sum fits int32 (header) */
#define QFI_FX_DEG2RAD 0.017453292519943295

static int bit_length32(uint32_t v)
{
    int b = 0;
    while (v) {
        v >>= 1;
        b++;
    }
    return b;
}

qf_status qf_fx_adaptive_init(qf_fx_adaptive *f, const qf_fx_adaptive_settings *settings)
{
    if (!f) return QF_ERR_NULL;
    qf_adaptive_settings def;
    const qf_adaptive_settings *s = settings;
    if (!s) {
        def = qf_adaptive_defaults;
        def.form = QF_ADAPTIVE_INCREMENTAL;
        s = &def;
    }
    int n, knots;
    float a[QF_ADAPTIVE_MAX_KNOTS][QF_ADAPTIVE_MAX_TAPS];
    float knot_deg[QF_ADAPTIVE_MAX_KNOTS];
    qf_status st = qfi_adaptive_weights(s, &n, &knots, knot_deg, a);
    if (st != QF_OK) return st;
    if (s->form != QF_ADAPTIVE_INCREMENTAL) return QF_ERR_PARAM; /* no fixed-point direct form */
    int sum32 = 1;
    int32_t b[QF_ADAPTIVE_MAX_KNOTS][QF_ADAPTIVE_MAX_TAPS];
    for (int j = 0; j < QF_ADAPTIVE_MAX_KNOTS; j++) {
        /* B_k = -sum_{m > k} A_m (A_m at a[j][m - 1]), in double, stored
         * oldest displacement first: B_{n-1-m} at [j][m] */
        double basis[QF_ADAPTIVE_MAX_TAPS], acc = 0.0, abs_sum = 0.0;
        for (int k = QF_ADAPTIVE_MAX_TAPS - 1; k >= 0; k--) {
            acc += j < knots ? (double)a[j][k] : 0.0;
            basis[k] = -acc;
        }
        for (int m = 0; m < QF_ADAPTIVE_MAX_TAPS; m++) {
            const double v = m < n ? basis[n - 1 - m] : 0.0;
            if (!(fabs(v) < QFI_FX_B_MAX)) return QF_ERR_PARAM;
            abs_sum += fabs(v);
            b[j][m] = (int32_t)lrint(v * QFI_FX_B_ONE);
        }
        if (!(abs_sum < QFI_FX_B_SUM)) return QF_ERR_PARAM;
        if (abs_sum > QFI_FX_B_SUM32) sum32 = 0;
    }
    st = qf_fx_guard_init(&f->guard, &s->guard);
    if (st != QF_OK) return st;
    const int m = s->speed_window;
    for (int j = 0; j < QF_ADAPTIVE_MAX_KNOTS; j++) {
        for (int k = 0; k < QF_ADAPTIVE_MAX_TAPS; k++) {
            f->b[j][k] = b[j][k];
            if (j + 1 < QF_ADAPTIVE_MAX_KNOTS)
                f->d[j][k] = j + 1 < knots ? b[j + 1][k] - b[j][k] : 0;
        }
        /* the knot as a threshold of u = |sum of M displacements| (half
         * angles): v = 2u/M >= s_j  <=>  u >= s_j M / 2 */
        f->knot_u[j] =
            j < knots
                ? (int32_t)lrint((double)knot_deg[j] * QFI_FX_DEG2RAD * m / 2.0 * QFI_FX_U_ONE)
                : 0;
    }
    for (int j = 0; j < QF_ADAPTIVE_MAX_KNOTS; j++) {
        f->span_m[j] = 0;
        f->span_sh[j] = 0;
        const int32_t span = j + 1 < knots ? f->knot_u[j + 1] - f->knot_u[j] : 0;
        if (span > 0) {
            /* 1/span = m 2^-(29 + len), m in (2^29, 2^30]; t = du m 2^30 2^-(29 + len) */
            const int len = bit_length32((uint32_t)span);
            f->span_m[j] = (int32_t)lrint(ldexp(1.0, 29 + len) / (double)span);
            f->span_sh[j] = len - 1;
        }
    }
    f->sum32 = sum32;
    f->knot_count = knots;
    f->n = n;
    f->window = n + 1;
    f->speed_window = m;
    f->speed_lag = s->speed_lag;
    qf_fx_adaptive_reset(f);
    return QF_OK;
}

/* the ring length; the largest for an instance not initialised (a reset
 * before init must not write outside the rings) */
static int ring_taps(const qf_fx_adaptive *f)
{
    return f->n >= 1 && f->n <= QF_ADAPTIVE_MAX_TAPS ? f->n : QF_ADAPTIVE_MAX_TAPS;
}

/* the first sample held still: every displacement of the history is zero */
static void restart_orientation(qf_fx_adaptive *f, qf_fx_quat q)
{
    const qf_fx_vec3 zero = {0, 0, 0};
    for (int k = 0; k < 2 * ring_taps(f); k++)
        f->omega[k] = zero;
    f->prev_q = q;
    f->head = 0;
    f->count = 1;
}

static void restart_position(qf_fx_adaptive *f, qf_fx_pos p)
{
    for (int k = 0; k < 2 * ring_taps(f); k++)
        f->dp[k] = qfi_fx_pos(0, 0, 0);
    f->prev_p = p;
    f->position_started = 1;
}

/* |(x, y, z)| of a Q3.28 sum (|components| < 2^34) in Q6.25: the sum of
 * squares in Q50, then sqrt(s) = s / sqrt(s) by qfi_fx_rsqrt */
static int32_t speed_norm(int64_t x, int64_t y, int64_t z)
{
    const int32_t cx = (int32_t)(x >> 3), cy = (int32_t)(y >> 3), cz = (int32_t)(z >> 3);
    const uint32_t ax = (uint32_t)(cx < 0 ? -cx : cx), ay = (uint32_t)(cy < 0 ? -cy : cy),
                   az = (uint32_t)(cz < 0 ? -cz : cz);
    const uint64_t s = qfi_fx_umul64(ax, ax) + qfi_fx_umul64(ay, ay) + qfi_fx_umul64(az, az);
    if (s == 0) return 0;
    int e;
    const int32_t r = qfi_fx_rsqrt(s, 50, &e); /* 1/sqrt(s 2^-50) = r 2^(e - 30) */
    const int len = 64 - qfi_fx_clz64(s);
    const int extra = len > 32 ? len - 32 : 0;
    const uint32_t top = (uint32_t)(s >> extra); /* s ~ top 2^extra */
    /* u = s 2^-50 r 2^(e - 30) 2^25 = top r 2^(extra + e - 55) */
    const int sh = 55 - e - extra; /* 30..32 by the ranges above */
    const uint64_t prod = qfi_fx_umul64(top, (uint32_t)r);
    if (sh >= 64) return 0;
    if (sh <= 0) return INT32_MAX;
    return qfi_fx_sat32((int64_t)((prod + ((uint64_t)1 << (sh - 1))) >> sh));
}

/* The hat functions at u (adaptive.c's blend, on the scaled knots): the
 * segment and the weight t of its later knot, Q1.30 (0 with one knot). */
static int32_t blend(const qf_fx_adaptive *f, int32_t u, int *seg_out)
{
    int seg = 0;
    for (int j = 1; j + 1 < f->knot_count; j++)
        if (u >= f->knot_u[j]) seg = j;
    *seg_out = seg;
    if (f->knot_count < 2) return 0;
    if (f->span_m[seg] == 0) return u >= f->knot_u[seg] ? QF_FX_ONE : 0;
    const int32_t du = u - f->knot_u[seg]; /* both in [0, 2^31) */
    if (du <= 0) return 0;
    const int64_t t = qfi_fx_mul64(du, f->span_m[seg]) >> f->span_sh[seg];
    return t > QF_FX_ONE ? QF_FX_ONE : (int32_t)t;
}

/* exp of a tangent given in int64 Q28 components: beyond the Q3.28 range
 * (|component| >= 8 rad, reached only with sum |B| > 5 and displacements
 * near pi/2) it is exp(2^s (e / 2^s)), the angle reduced in int64 by
 * qfi_fx_exp_scaled (|e| < 15.9 pi/2 < 2^4.7 rad: s <= 2) */
static qf_fx_quat tangent_exp(int64_t x, int64_t y, int64_t z)
{
    const int64_t ax = x < 0 ? -x : x, ay = y < 0 ? -y : y, az = z < 0 ? -z : z;
    const int64_t m = ax > ay ? (ax > az ? ax : az) : (ay > az ? ay : az);
    if (m <= INT32_MAX) {
        const qf_fx_vec3 v = {(int32_t)x, (int32_t)y, (int32_t)z};
        return qfi_fx_exp(v);
    }
    int s = 1;
    while (s < 6 && (m >> s) > INT32_MAX)
        s++;
    const int64_t half = (int64_t)1 << (s - 1);
    const qf_fx_vec3 v = {qfi_fx_sat32((x + half) >> s), qfi_fx_sat32((y + half) >> s),
                          qfi_fx_sat32((z + half) >> s)};
    return qfi_fx_exp_scaled(v, (int32_t)QF_FX_TAU_ONE * (1 << s));
}

/* (rx, ry, rz) = sum_k bw[k] v[k], k = 0..n-1, for Q4.27 weights bw and
 * the n displacements v (orientation or position: fields x, y, z), exact in
 * int64 and rounded to nearest by 2^-27: the wide tap sum of both halves of
 * the step */
#define QFI_FX_TAP_SUM64(bw, v, n, rx, ry, rz)                                                     \
    do {                                                                                           \
        int64_t sx_ = 0, sy_ = 0, sz_ = 0;                                                         \
        for (int k_ = 0; k_ < (n); k_++) {                                                         \
            sx_ += qfi_fx_mul64((bw)[k_], (v)[k_].x);                                              \
            sy_ += qfi_fx_mul64((bw)[k_], (v)[k_].y);                                              \
            sz_ += qfi_fx_mul64((bw)[k_], (v)[k_].z);                                              \
        }                                                                                          \
        const int64_t half_ = (int64_t)1 << 26;                                                    \
        (rx) = (sx_ + half_) >> 27;                                                                \
        (ry) = (sy_ + half_) >> 27;                                                                \
        (rz) = (sz_ + half_) >> 27;                                                                \
    } while (0)

qf_status qf_fx_adaptive_step(qf_fx_adaptive *f, const qf_fx_sample *in, qf_fx_pose *out)
{
    qf_fx_quat q;
    qf_fx_pos p;
    QFI_ADAPTIVE_ADMIT_OR_RETURN(f, in, &q, &p, out);
    const int n = f->n;
    qf_fx_vec3 *omega = f->omega;
    /* newest displacement log(q_{i-1}^-1 q_i), short arc (q sign-aligned) */
    const qf_fx_vec3 wn = qfi_fx_log(qfi_fx_between_unit(f->prev_q, q));
    f->prev_q = q;
    const int h = f->head + 1 == n ? 0 : f->head + 1;
    f->head = h;
    omega[h] = omega[h + n] = wn;
    const qf_fx_vec3 *wi = &omega[h + 1]; /* wi[n - 1 - j] = w_{i-j} */
    const int m = f->speed_window, lag = f->speed_lag;
    int64_t sx = 0, sy = 0, sz = 0;
    for (int j = n - lag - m; j < n - lag; j++) { /* w_{i-L-M+1} .. w_{i-L} */
        sx += wi[j].x;
        sy += wi[j].y;
        sz += wi[j].z;
    }
    int seg;
    const int32_t t = blend(f, speed_norm(sx, sy, sz), &seg);
    const int32_t *bw = f->b[seg];
    int32_t blended[QF_ADAPTIVE_MAX_TAPS];
    if (t != 0) { /* b = B^(seg) + t D^(seg): |b| < 8, so Q4.27 holds it */
        const int32_t *b0 = f->b[seg], *d = f->d[seg];
        const qfi_fx_sp ts = qfi_fx_split(t);
        for (int k = 0; k < n; k++)
            blended[k] = b0[k] + qfi_fx_mulsp_rn(ts, qfi_fx_split(d[k]), 30);
        bw = blended;
    }
    int64_t ex, ey, ez; /* the tangent, Q28 */
    if (f->sum32) {
        /* Q4.27 x Q3.28 -> Q4.27 (|sum| < 9.9 pi/2 < 16) */
        const qf_fx_vec3 e27 = qfi_fx_tap_sum32(bw, wi, n, 28);
        ex = (int64_t)e27.x * 2;
        ey = (int64_t)e27.y * 2;
        ez = (int64_t)e27.z * 2;
    } else {
        QFI_FX_TAP_SUM64(bw, wi, n, ex, ey, ez); /* Q4.27 x Q3.28 -> Q28 */
    }
    f->last.q = qfi_fx_mul_unit(q, tangent_exp(ex, ey, ez));
    if (f->guard.has_position) {
        if (!f->position_started) restart_position(f, p);
        const qf_fx_pos dpn = qfi_fx_pos(qfi_fx_sat32((int64_t)p.x - f->prev_p.x),
                                         qfi_fx_sat32((int64_t)p.y - f->prev_p.y),
                                         qfi_fx_sat32((int64_t)p.z - f->prev_p.z));
        f->dp[h] = f->dp[h + n] = dpn;
        f->prev_p = p;
        const qf_fx_pos *di = &f->dp[h + 1];
        int64_t px, py, pz;
        QFI_FX_TAP_SUM64(bw, di, n, px, py, pz);
        f->last.p =
            qfi_fx_pos(qfi_fx_sat32(p.x + px), qfi_fx_sat32(p.y + py), qfi_fx_sat32(p.z + pz));
    } else {
        f->last.p = p;
    }
    return qfi_adaptive_finish(f, f->window, out);
}

void qf_fx_adaptive_reset(qf_fx_adaptive *f)
{
    if (!f) return;
    qf_fx_guard_reset(&f->guard);
    qfi_adaptive_reset_history(f, QF_FX_QUAT_IDENTITY, qfi_fx_pos(0, 0, 0));
}

qf_status qf_fx_adaptive_set(qf_fx_adaptive_settings *s, const char *key, const char *value)
{
    return qf_adaptive_set(s, key, value);
}
