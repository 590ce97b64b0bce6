/* SPDX-License-Identifier: MIT */
#include "qfilter/adaptive.h"

#include <stddef.h>

#include "qfilter/kernel.h"
#include "qfilter/quat.h"

#include "adaptive_scaffold.h" /* the step scaffold, shared with fx_adaptive.c */
#include "guard_inline.h"
#include "parse.h"
#include "quat_fast.h"

#define QFI_DEG2RAD   0.017453292519943295f
#define QFI_MAX_AHEAD 64.0f

/* The defaults' 16-tap slow ramp needs QF_MAX_TAPS >= 17. With a smaller
 * capacity they are not truncated: the kernel lengths are 0, which init
 * rejects (QF_ERR_PARAM), so the family must be given kernels that fit. */
#if QF_ADAPTIVE_MAX_TAPS >= 16
#define QFI_DEFAULT_SLOW 16
#define QFI_DEFAULT_FAST 8
#define QFI_DEFAULT_KERNELS                                                                        \
    {                                                                                              \
        {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16}, { 1, 2, 3, 4, 5, 6, 7, 8 }        \
    }
#else
#define QFI_DEFAULT_SLOW 0
#define QFI_DEFAULT_FAST 0
#define QFI_DEFAULT_KERNELS                                                                        \
    {                                                                                              \
        {0}, { 0 }                                                                                 \
    }
#endif

const qf_adaptive_settings qf_adaptive_defaults = {QFI_DEFAULT_SLOW,
                                                   QFI_DEFAULT_FAST,
                                                   {QFI_DEFAULT_KERNELS},
                                                   0.0f,
                                                   0.0f,
                                                   0.2f,
                                                   1.5f,
                                                   6,
                                                   0,
                                                   0,
                                                   {0},
                                                   {0},
                                                   QF_ADAPTIVE_DIRECT,
                                                   QF_GUARD_DEFAULTS_INIT};

/* the weight sets must fit the kernels' storage they share */
typedef char
    qfi_adaptive_weights_fit_kernels[sizeof(((qf_adaptive_coefficients *)0)->weights) <=
                                             sizeof(((qf_adaptive_coefficients *)0)->kernel)
                                         ? 1
                                         : -1];

/* The weights A_1..A_n of one kernel (header; docs/filters.md): the
 * straight line fitted to the offsets by least squares weighted with c_k,
 * read at age -ahead (§4.3.2's constant-velocity extrapolation folded into
 * the kernel). Computed once at init. */
static qf_status line_weights(const float *kernel, int length, float ahead, int n, float *a)
{
    float c[QF_ADAPTIVE_WINDOW];
    float sum = 0.0f, abs_sum = 0.0f;
    for (int k = 0; k <= n; k++)
        c[k] = 0.0f;
    for (int j = 0; j < length; j++) {
        sum += kernel[j];
        abs_sum += fabsf(kernel[j]);
    }
    /* finite, and not summing to zero (the scale would blow up) */
    if (!(abs_sum <= 3.0e38f) || !(fabsf(sum) > 1e-6f * abs_sum)) return QF_ERR_PARAM;
    for (int j = 0; j < length; j++)
        c[length - 1 - j] = kernel[j] / sum; /* by age: c_0 is the newest */
    float d = 0.0f, var = 0.0f;
    for (int k = 0; k <= n; k++)
        d += (float)k * c[k];
    for (int k = 0; k <= n; k++)
        var += c[k] * ((float)k - d) * ((float)k - d);
    const float slope = var > 1e-6f ? (ahead + d) / var : 0.0f;
    for (int k = 1; k <= n; k++)
        a[k - 1] = c[k] * (1.0f - slope * ((float)k - d));
    for (int k = n + 1; k <= QF_ADAPTIVE_MAX_TAPS; k++)
        a[k - 1] = 0.0f;
    return QF_OK;
}

static int ahead_ok(float v) { return v >= 0.0f && v <= QFI_MAX_AHEAD; }
static int speed_ok(float v) { return v >= 0.0f && v <= 180.0f; }

/* Explicit weights: finite, bounded (QF_ADAPTIVE_MAX_ABS_WEIGHT, header). */
static int weights_ok(const float *a, int n)
{
    float abs_sum = 0.0f;
    for (int k = 0; k < n; k++)
        abs_sum += fabsf(a[k]);
    return abs_sum <= QF_ADAPTIVE_MAX_ABS_WEIGHT; /* false for NaN and inf */
}

qf_status qfi_adaptive_weights(const qf_adaptive_settings *s, int *n_out, int *knots_out,
                               float knot_deg[QF_ADAPTIVE_MAX_KNOTS],
                               float a[QF_ADAPTIVE_MAX_KNOTS][QF_ADAPTIVE_MAX_TAPS])
{
    const int explicit_form = s->knot_count != 0;
    int n;
    int knots;
    for (int j = 0; j < QF_ADAPTIVE_MAX_KNOTS; j++)
        for (int k = 0; k < QF_ADAPTIVE_MAX_TAPS; k++)
            a[j][k] = 0.0f;
    if (explicit_form) {
        knots = s->knot_count;
        if (knots < 1 || knots > QF_ADAPTIVE_MAX_KNOTS) return QF_ERR_PARAM;
        n = s->weight_length[0];
        if (n < 1 || n > QF_ADAPTIVE_MAX_KNOT_TAPS) return QF_ERR_PARAM;
        for (int j = 0; j < knots; j++) {
            if (s->weight_length[j] != n || !weights_ok(s->coef.weights[j], n) ||
                !speed_ok(s->knots_deg[j]) || (j > 0 && !(s->knots_deg[j - 1] <= s->knots_deg[j])))
                return QF_ERR_PARAM;
            knot_deg[j] = s->knots_deg[j];
            for (int k = 0; k < QF_ADAPTIVE_MAX_TAPS; k++)
                a[j][k] = 0.0f;
            for (int k = 0; k < n; k++)
                a[j][k] = s->coef.weights[j][k];
        }
    } else {
        if (s->slow_length < 1 || s->slow_length > QF_ADAPTIVE_MAX_TAPS || s->fast_length < 1 ||
            s->fast_length > QF_ADAPTIVE_MAX_TAPS)
            return QF_ERR_PARAM;
        n = s->slow_length > s->fast_length ? s->slow_length : s->fast_length;
        if (!ahead_ok(s->slow_ahead) || !ahead_ok(s->fast_ahead) || !speed_ok(s->speed_lo_deg) ||
            !speed_ok(s->speed_hi_deg) || !(s->speed_lo_deg <= s->speed_hi_deg))
            return QF_ERR_PARAM;
        /* the generator of the 2-knot form (header) */
        qf_status st = line_weights(s->coef.kernel.slow, s->slow_length, s->slow_ahead, n, a[0]);
        if (st != QF_OK) return st;
        st = line_weights(s->coef.kernel.fast, s->fast_length, s->fast_ahead, n, a[1]);
        if (st != QF_OK) return st;
        knots = 2;
        knot_deg[0] = s->speed_lo_deg;
        knot_deg[1] = s->speed_hi_deg;
    }
    if (s->speed_window < 1 || s->speed_lag < 0 || s->speed_lag > n - s->speed_window)
        return QF_ERR_PARAM;
    if (s->form != QF_ADAPTIVE_DIRECT && s->form != QF_ADAPTIVE_INCREMENTAL) return QF_ERR_PARAM;
    *n_out = n;
    *knots_out = knots;
    return QF_OK;
}

qf_status qf_adaptive_init(qf_adaptive *f, const qf_adaptive_settings *settings)
{
    if (!f) return QF_ERR_NULL;
    const qf_adaptive_settings *s = settings ? settings : &qf_adaptive_defaults;
    int n, knots;
    float a[QF_ADAPTIVE_MAX_KNOTS][QF_ADAPTIVE_MAX_TAPS];
    float knot_deg[QF_ADAPTIVE_MAX_KNOTS];
    const qf_status wst = qfi_adaptive_weights(s, &n, &knots, knot_deg, a);
    if (wst != QF_OK) return wst;
    if (s->form == QF_ADAPTIVE_INCREMENTAL) {
        /* the displacement basis (header): B_k = -sum_{m > k} A_m, k = 0..n-1,
         * summed oldest first in double (A_m at a[j][m - 1], zero beyond n) */
        for (int j = 0; j < knots; j++) {
            /* stored in window order, oldest displacement first: B_{n-1-m} at
             * [j][m], so the step runs through weights and ring together */
            float b_basis[QF_ADAPTIVE_MAX_TAPS];
            double b = 0.0;
            for (int k = QF_ADAPTIVE_MAX_TAPS - 1; k >= 0; k--) {
                b += (double)a[j][k]; /* A_{k+1} */
                b_basis[k] = (float)-b;
            }
            for (int m = 0; m < QF_ADAPTIVE_MAX_TAPS; m++)
                a[j][m] = m < n ? b_basis[n - 1 - m] : 0.0f;
        }
    }
    const qf_status st = qf_guard_init(&f->guard, &s->guard);
    if (st != QF_OK) return st;
    if (s->form == QF_ADAPTIVE_INCREMENTAL) {
        /* the pairs (B^(s)_m, D^(s)_m) of each segment (header), so that the
         * blend is one multiply-add a tap on one load; with one knot D = B
         * and the blend weight is 0 */
        const int segments = knots > 1 ? knots - 1 : 1;
        for (int k = 0; k < QF_ADAPTIVE_MAX_KNOTS * QF_ADAPTIVE_MAX_TAPS; k++)
            f->w.pair[k] = 0.0f;
        for (int j = 0; j < segments; j++) {
            const int base = 2 * j * n;
            float *pr = &f->w.pair[base];
            for (int k = 0; k < n; k++, pr += 2) {
                pr[0] = a[j][k];
                pr[1] = knots > 1 ? a[j + 1][k] - a[j][k] : a[j][k];
            }
        }
    } else {
        for (int j = 0; j < QF_ADAPTIVE_MAX_KNOTS; j++)
            for (int k = 0; k < QF_ADAPTIVE_MAX_TAPS; k++)
                f->w.a[j][k] = j < knots ? a[j][k] : 0.0f;
    }
    for (int j = 0; j < QF_ADAPTIVE_MAX_KNOTS; j++) {
        f->knot[j] = j < knots ? knot_deg[j] * QFI_DEG2RAD : 0.0f;
        f->knot_inv_span[j] = 0.0f;
        if (j + 1 < knots) {
            const float span = (knot_deg[j + 1] - knot_deg[j]) * QFI_DEG2RAD;
            f->knot_inv_span[j] = span > 0.0f ? 1.0f / span : 0.0f;
        }
    }
    f->knot_count = knots;
    f->form = s->form;
    f->n = n;
    f->window = n + 1;
    f->speed_window = s->speed_window;
    f->speed_lag = s->speed_lag;
    qf_adaptive_reset(f);
    return QF_OK;
}

/* (Re)start on q: the history is the first sample held still (docs/filters.md),
 * so every offset of the warm-up is zero until real samples replace it. */
static void restart_orientation(qf_adaptive *f, qf_quat q)
{
    if (f->form == QF_ADAPTIVE_INCREMENTAL) {
        /* every displacement of the virtual history is zero */
        for (int k = 0; k < 2 * f->n; k++)
            f->ring.incremental.d[k].omega = qfi_vec3(0.0f, 0.0f, 0.0f);
    } else {
        for (int k = 0; k < 2 * f->window; k++)
            f->ring.direct.q[k] = q;
    }
    f->prev_q = q;
    f->head = 0;
    f->count = 1;
}

static void restart_position(qf_adaptive *f, qf_vec3 p)
{
    /* incremental: the position displacements of the virtual history are
     * zero; rather than written, they are left out of the sum (a zero term
     * adds +0 to a +0 sum: the same bits), position_started counting the
     * real ones (header) */
    if (f->form != QF_ADAPTIVE_INCREMENTAL)
        for (int k = 0; k < 2 * f->window; k++)
            f->ring.direct.p[k] = p;
    f->prev_p = p;
    f->position_started = 1;
}

void qf_adaptive_reset(qf_adaptive *f)
{
    if (!f) return;
    qf_guard_reset(&f->guard);
    qfi_adaptive_reset_history(f, QF_QUAT_IDENTITY, qfi_vec3(0.0f, 0.0f, 0.0f));
}

/* The hat functions: the segment [s_j, s_{j+1}] holding the speed (the last
 * knot not above it, at most K - 2), then the linear blend t between its two
 * weight sets, clamped to 0..1 beyond the end knots. */
static float blend(const qf_adaptive *f, float speed, int *seg_out, int *next_out)
{
    int seg = 0;
    for (int j = 1; j + 1 < f->knot_count; j++)
        if (speed >= f->knot[j]) seg = j;
    const int next = f->knot_count > 1 ? seg + 1 : 0;
    float t;
    if (f->knot_inv_span[seg] > 0.0f) {
        t = (speed - f->knot[seg]) * f->knot_inv_span[seg];
        t = t < 0.0f ? 0.0f : (t > 1.0f ? 1.0f : t);
    } else {
        t = speed >= f->knot[seg] && next != seg ? 1.0f : 0.0f;
    }
    *seg_out = seg;
    *next_out = next;
    return t;
}

/* blend for the incremental step, inlined: the same segment (the knots are
 * non-decreasing, so the search stops at the first knot above the speed)
 * and the same t, 0 with one knot (next == seg) */
static inline float blend_inc(const qf_adaptive *f, float speed, int *seg_out)
{
    int seg = 0;
#if QF_ADAPTIVE_MAX_KNOTS == 4
    /* the inner knots 1 and 2, unrolled */
    const int k = f->knot_count;
    if (k > 2 && speed >= f->knot[1]) seg = k > 3 && speed >= f->knot[2] ? 2 : 1;
#else
    for (int j = 1; j + 1 < f->knot_count && speed >= f->knot[j]; j++)
        seg = j;
#endif
    *seg_out = seg;
    const float inv = f->knot_inv_span[seg], k0 = f->knot[seg];
    if (inv > 0.0f) {
        const float t = (speed - k0) * inv;
        return t < 0.0f ? 0.0f : (t > 1.0f ? 1.0f : t);
    }
    return speed >= k0 && f->knot_count > 1 ? 1.0f : 0.0f;
}

/* acc + a b, the product rounded, then the sum: on cores with a
 * single-precision FPU (Cortex-M4F, M7) one VMLA, which rounds exactly so
 * (it is not the fused VFMA: the same bits as the two operations, which gcc
 * writes at -O2 for its cycle costs; the instruction counts of
 * port/cortex-m are per instruction); elsewhere the C expression */
#if defined(__GNUC__) && defined(__arm__) && defined(__ARM_FP) && (__ARM_FP & 4)
static inline float qfi_mla(float acc, float a, float b)
{
    __asm__("vmla.f32 %0, %1, %2" : "+t"(acc) : "t"(a), "t"(b));
    return acc;
}
#else
static inline float qfi_mla(float acc, float a, float b) { return acc + a * b; }
#endif

/* One tap of the sums below: e += b w of the ring entry r, and with
 * positions d += b dp (its products and sums as qfi_v3_madd's) */
#define QFI_ADAPTIVE_TAP(b, r, positions)                                                          \
    ex = qfi_mla(ex, b, (r).omega.x);                                                              \
    ey = qfi_mla(ey, b, (r).omega.y);                                                              \
    ez = qfi_mla(ez, b, (r).omega.z);                                                              \
    if (positions) {                                                                               \
        dx = qfi_mla(dx, b, (r).dp.x);                                                             \
        dy = qfi_mla(dy, b, (r).dp.y);                                                             \
        dz = qfi_mla(dz, b, (r).dp.z);                                                             \
    }

/* e += sum_k (B_k + t D_k) w_k over the count ring entries from r with
 * their pairs from bd, in order, two taps an iteration; with positions
 * also d += sum_k (B_k + t D_k) dp_k with the same weights (dacc is not
 * read without). A macro that defines the two functions, tangent_sum and
 * both_sums, each with its constant `positions` (the code of the two
 * functions written out). */
#define QFI_ADAPTIVE_SUMS_DEFINE(name, positions)                                                  \
    static inline void name(qf_vec3 *acc, qf_vec3 *dacc, const float *bd, float t,                 \
                            const qf_adaptive_delta *r, int count)                                 \
    {                                                                                              \
        float ex = acc->x, ey = acc->y, ez = acc->z, dx = 0.0f, dy = 0.0f, dz = 0.0f;              \
        if (positions) {                                                                           \
            dx = dacc->x;                                                                          \
            dy = dacc->y;                                                                          \
            dz = dacc->z;                                                                          \
        }                                                                                          \
        for (int c = count >> 1; c > 0; c--, r += 2, bd += 4) {                                    \
            const float b0 = qfi_mla(bd[0], t, bd[1]), b1 = qfi_mla(bd[2], t, bd[3]);              \
            QFI_ADAPTIVE_TAP(b0, r[0], positions)                                                  \
            QFI_ADAPTIVE_TAP(b1, r[1], positions)                                                  \
        }                                                                                          \
        if (count & 1) {                                                                           \
            const float b = qfi_mla(bd[0], t, bd[1]);                                              \
            QFI_ADAPTIVE_TAP(b, r[0], positions)                                                   \
        }                                                                                          \
        *acc = qfi_vec3(ex, ey, ez);                                                               \
        if (positions) *dacc = qfi_vec3(dx, dy, dz);                                               \
    }
QFI_ADAPTIVE_SUMS_DEFINE(tangent_sum, 0)
QFI_ADAPTIVE_SUMS_DEFINE(both_sums, 1)

/* The incremental form (header): one displacement a step, the blended
 * weights in the displacement basis on the last n of them. */
static qf_status step_incremental(qf_adaptive *f, qf_quat q, qf_vec3 p, qf_pose *out)
{
    const int n = f->n;
    qf_adaptive_delta *ring = f->ring.incremental.d;
    /* newest displacement log(q_{i-1}^-1 q_i); the guard sign-aligned q_i,
     * so this is the short arc */
    const qf_vec3 wn = qfi_log_small(qfi_between(f->prev_q, q));
    f->prev_q = q;
    int h = f->head + 1 == n ? 0 : f->head + 1;
    f->head = h;
    ring[h].omega = ring[h + n].omega = wn;
    /* w_{i-j} sits at h + n - j; the window [h+1, h+n] is oldest..newest */
    const qf_adaptive_delta *ri = &ring[h + 1]; /* ri[n - 1 - j] holds w_{i-j} */
    const int m = f->speed_window, lag = f->speed_lag;
    /* w_{i-L-M+1} .. w_{i-L}, summed from the first (0 + w = w: the same
     * bits but for the sign of a zero, which the squares below drop) */
    const qf_adaptive_delta *rs = &ri[n - lag - m], *rs_end = &ri[n - lag];
    qf_vec3 xm = rs->omega;
    for (rs++; rs < rs_end; rs++)
        xm = qfi_v3_add(xm, rs->omega);
    const float speed = 2.0f * sqrtf(qfi_v3_dot(xm, xm)) / (float)m;
    int seg;
    /* one knot: no segment, the pairs hold (B, B) and t is 0 */
    const float t = blend_inc(f, speed, &seg);
    const int base = 2 * seg * n;
    const float *bd = &f->w.pair[base]; /* (B_k, D_k) go with ri[k] (init) */
    qf_vec3 e = qfi_vec3(0.0f, 0.0f, 0.0f);
    if (!f->guard.has_position) {
        tangent_sum(&e, NULL, bd, t, ri, n);
        f->last.q = qfi_mul(q, qfi_exp_small(e));
        f->last.p = p;
    } else {
        if (!f->position_started) restart_position(f, p);
        ring[h].dp = ring[h + n].dp = qfi_v3_sub(p, f->prev_p);
        f->prev_p = p;
        /* the oldest entries of the window from before the positions
         * started are zero displacements (restart_position): left out */
        int real = f->position_started;
        if (real <= n) f->position_started = ++real;
        const int start = n - (real - 1);
        if (start > 0) tangent_sum(&e, NULL, bd, t, ri, start);
        qf_vec3 d = qfi_vec3(0.0f, 0.0f, 0.0f);
        const int skip = 2 * start;
        both_sums(&e, &d, bd + skip, t, ri + start, n - start);
        f->last.q = qfi_mul(q, qfi_exp_small(e));
        f->last.p = qfi_v3_add(p, d);
    }
    return qfi_adaptive_finish(f, f->window, out);
}

qf_status qf_adaptive_step(qf_adaptive *f, const qf_sample *in, qf_pose *out)
{
    qf_quat q;
    qf_vec3 p;
    QFI_ADAPTIVE_ADMIT_OR_RETURN(f, in, &q, &p, out);
    if (f->form == QF_ADAPTIVE_INCREMENTAL) return step_incremental(f, q, p, out);
    const int w = f->window, n = f->n;
    qf_quat *ring_q = f->ring.direct.q;
    qf_vec3 *ring_p = f->ring.direct.p;
    int h = f->head + 1 == w ? 0 : f->head + 1;
    f->head = h;
    ring_q[h] = ring_q[h + w] = q;
    /* q_{i-k} sits at h + w - k (the window [h+1, h+w] is oldest..newest) */
    qf_vec3 x[QF_ADAPTIVE_MAX_TAPS];
    const qf_quat q_inv = qfi_conj(q);
    /* the library's out-of-line log (the short arc of q_i^-1 q_{i-k}),
     * called n times: one copy of the kernel keeps the step's code small */
    const int m = f->speed_window, lag = f->speed_lag;
    qf_vec3 xm = qfi_vec3(0.0f, 0.0f, 0.0f); /* x_M, M = speed_window <= n (init) */
    for (int k = 1; k <= n; k++) {
        x[k - 1] = qf_quat_log(qfi_mul(q_inv, ring_q[h + w - k]));
        if (k == m) xm = x[k - 1];
    }
    /* recent speed, full angle per sample: 2|log(q_{i-L}^-1 q_{i-L-M})|/M
     * (L = 0: the offset x_M already computed) */
    if (lag > 0) xm = qf_quat_log(qfi_mul(qfi_conj(ring_q[h + w - lag]), ring_q[h + w - lag - m]));
    const float speed = 2.0f * sqrtf(qfi_v3_dot(xm, xm)) / (float)m;
    int seg, next; /* the hat functions (blend) */
    const float t = blend(f, speed, &seg, &next);
    const float *a0 = f->w.a[seg], *a1 = f->w.a[next];
    float a[QF_ADAPTIVE_MAX_TAPS];
    qf_vec3 e = qfi_vec3(0.0f, 0.0f, 0.0f);
    for (int k = 0; k < n; k++) {
        a[k] = a0[k] + t * (a1[k] - a0[k]);
        e = qfi_v3_madd(e, a[k], x[k]);
    }
    f->last.q = qfi_mul(q, qf_quat_exp(e));
    if (f->guard.has_position) {
        if (!f->position_started) restart_position(f, p);
        ring_p[h] = ring_p[h + w] = p;
        qf_vec3 d = qfi_vec3(0.0f, 0.0f, 0.0f);
        for (int k = 1; k <= n; k++)
            d = qfi_v3_madd(d, a[k - 1], qfi_v3_sub(ring_p[h + w - k], p));
        f->last.p = qfi_v3_add(p, d);
    } else {
        f->last.p = p;
    }
    return qfi_adaptive_finish(f, w, out);
}

static qf_status set_float(float *dst, const char *value, int (*ok)(float))
{
    float v;
    if (qfp_float(value, &v) != QF_OK || !ok(v)) return QF_ERR_PARAM;
    *dst = v;
    return QF_OK;
}

static qf_status set_kernel(float *kernel, int *length, const char *value)
{
    float v[QF_ADAPTIVE_MAX_TAPS];
    int n = 0;
    if (qfp_float_list(value, v, QF_ADAPTIVE_MAX_TAPS, &n) != QF_OK) return QF_ERR_PARAM;
    for (int k = 0; k < QF_ADAPTIVE_MAX_TAPS; k++)
        kernel[k] = k < n ? v[k] : 0.0f;
    *length = n;
    return QF_OK;
}

static qf_status set_ramp(float *kernel, int *length, const char *value)
{
    int n;
    if (qfp_int(value, &n) != QF_OK || n < 1 || n > QF_ADAPTIVE_MAX_TAPS) return QF_ERR_PARAM;
    for (int k = 0; k < QF_ADAPTIVE_MAX_TAPS; k++)
        kernel[k] = k < n ? (float)(k + 1) : 0.0f;
    *length = n;
    return QF_OK;
}

static qf_status set_binomial(float *kernel, int *length, const char *value)
{
    int order;
    if (qfp_int(value, &order) != QF_OK || order < 0 || order > QF_ADAPTIVE_MAX_TAPS - 1)
        return QF_ERR_PARAM;
    float row[QF_MAX_TAPS];
    if (qf_kernel_binomial(order, row, QF_MAX_TAPS) != QF_OK) return QF_ERR_PARAM;
    for (int k = 0; k < QF_ADAPTIVE_MAX_TAPS; k++)
        kernel[k] = k <= order ? row[k] : 0.0f;
    *length = order + 1;
    return QF_OK;
}

qf_status qf_adaptive_set(qf_adaptive_settings *s, const char *key, const char *value)
{
    if (!s || !key || !value) return QF_ERR_NULL;
    /* the kernels share their storage with the explicit weights (header) */
    const int generator = s->knot_count == 0;
    /* the kernel keys, for the slow kernel and the fast: its taps, a ramp,
     * a binomial row */
    static const char *const kernel_key[2][3] = {{"slow", "slow_ramp", "slow_binomial"},
                                                 {"fast", "fast_ramp", "fast_binomial"}};
    static qf_status (*const kernel_set[3])(float *, int *, const char *) = {set_kernel, set_ramp,
                                                                             set_binomial};
    for (int which = 0; which < 2; which++) {
        float *kernel = which ? s->coef.kernel.fast : s->coef.kernel.slow;
        int *length = which ? &s->fast_length : &s->slow_length;
        for (int form = 0; form < 3; form++)
            if (qfp_eq(key, kernel_key[which][form]))
                return generator ? kernel_set[form](kernel, length, value) : QF_ERR_PARAM;
    }
    if (qfp_eq(key, "slow_ahead")) return set_float(&s->slow_ahead, value, ahead_ok);
    if (qfp_eq(key, "fast_ahead")) return set_float(&s->fast_ahead, value, ahead_ok);
    if (qfp_eq(key, "ahead")) {
        qf_status st = set_float(&s->slow_ahead, value, ahead_ok);
        if (st == QF_OK) s->fast_ahead = s->slow_ahead;
        return st;
    }
    if (qfp_eq(key, "speed_lo")) return set_float(&s->speed_lo_deg, value, speed_ok);
    if (qfp_eq(key, "speed_hi")) return set_float(&s->speed_hi_deg, value, speed_ok);
    if (qfp_eq(key, "speed_lag")) {
        int lag;
        if (qfp_int(value, &lag) != QF_OK || lag < 0 || lag > QF_ADAPTIVE_MAX_TAPS - 1)
            return QF_ERR_PARAM;
        s->speed_lag = lag;
        return QF_OK;
    }
    if (qfp_eq(key, "knots")) {
        float v[QF_ADAPTIVE_MAX_KNOTS];
        int count = 0;
        if (qfp_float_list(value, v, QF_ADAPTIVE_MAX_KNOTS, &count) != QF_OK) return QF_ERR_PARAM;
        for (int j = 0; j < count; j++)
            if (!speed_ok(v[j]) || (j > 0 && !(v[j - 1] <= v[j]))) return QF_ERR_PARAM;
        if (generator) { /* the kernels leave the shared storage: no stale weights */
            for (int j = 0; j < QF_ADAPTIVE_MAX_KNOTS; j++) {
                s->weight_length[j] = 0;
                for (int k = 0; k < QF_ADAPTIVE_MAX_KNOT_TAPS; k++)
                    s->coef.weights[j][k] = 0.0f;
            }
        }
        for (int j = 0; j < QF_ADAPTIVE_MAX_KNOTS; j++)
            s->knots_deg[j] = j < count ? v[j] : 0.0f;
        s->knot_count = count;
        return QF_OK;
    }
    for (int j = 0; j < QF_ADAPTIVE_MAX_KNOTS; j++) {
        /* "weights0" .. "weights3": the digit names the knot */
        const char name[] = {'w', 'e', 'i', 'g', 'h', 't', 's', (char)('0' + j), '\0'};
        if (!qfp_eq(key, name)) continue;
        float v[QF_ADAPTIVE_MAX_KNOT_TAPS];
        int count = 0;
        if (j >= s->knot_count ||
            qfp_float_list(value, v, QF_ADAPTIVE_MAX_KNOT_TAPS, &count) != QF_OK ||
            !weights_ok(v, count))
            return QF_ERR_PARAM;
        for (int k = 0; k < QF_ADAPTIVE_MAX_KNOT_TAPS; k++)
            s->coef.weights[j][k] = k < count ? v[k] : 0.0f;
        s->weight_length[j] = count;
        return QF_OK;
    }
    if (qfp_eq(key, "form")) {
        /* QF_ADAPTIVE_DIRECT, QF_ADAPTIVE_INCREMENTAL */
        static const char *const forms[] = {"direct", "incremental"};
        const int v = qfp_choice(value, forms, 2);
        if (v >= 0) s->form = v;
        return v >= 0 ? QF_OK : QF_ERR_PARAM;
    }
    if (qfp_eq(key, "speed_window")) {
        int m;
        if (qfp_int(value, &m) != QF_OK || m < 1 || m > QF_ADAPTIVE_MAX_TAPS) return QF_ERR_PARAM;
        s->speed_window = m;
        return QF_OK;
    }
    return QF_ERR_PARAM;
}
