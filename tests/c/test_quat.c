/* SPDX-License-Identifier: MIT */
/* Quaternion maths: identities, edge cases and bad input of every function
 * in qfilter/quat.h and of the inline kernels. References are double libm
 * evaluated on the same float inputs. */
#include "testutil.h"

#include <float.h>
#include <string.h>

#include "quat_inline.h"

#define PI_D      3.14159265358979323846
#define SQRT1_2_D 0.70710678118654752440

#define N_RANDOM 20000

static qf_quat rand_quat(uint64_t *rng)
{
    double ax = tu_rand(rng) - 0.5, ay = tu_rand(rng) - 0.5, az = tu_rand(rng) - 0.5;
    return tu_axis_angle(ax, ay, az + 1e-9, 2.0 * PI_D * tu_rand(rng));
}

static int quat_finite(qf_quat q)
{
    return isfinite(q.w) && isfinite(q.x) && isfinite(q.y) && isfinite(q.z);
}
static int vec_finite(qf_vec3 v) { return isfinite(v.x) && isfinite(v.y) && isfinite(v.z); }
static double quat_norm_d(qf_quat q)
{
    return sqrt((double)q.w * q.w + (double)q.x * q.x + (double)q.y * q.y + (double)q.z * q.z);
}
static double vec_norm_d(qf_vec3 v)
{
    return sqrt((double)v.x * v.x + (double)v.y * v.y + (double)v.z * v.z);
}
static double max_diff4(qf_quat a, qf_quat b)
{
    return fmax(fmax(fabs(a.w - b.w), fabs(a.x - b.x)), fmax(fabs(a.y - b.y), fabs(a.z - b.z)));
}
static double max_diff3(qf_vec3 a, qf_vec3 b)
{
    return fmax(fabs(a.x - b.x), fmax(fabs(a.y - b.y), fabs(a.z - b.z)));
}

/* exact log of the float q in double: (atan2(|v|, |w|)/|v|) v, shortest arc */
static void ref_log(qf_quat q, double out[3])
{
    double w = q.w, x = q.x, y = q.y, z = q.z;
    if (w < 0) w = -w, x = -x, y = -y, z = -z;
    double s = sqrt(x * x + y * y + z * z), n = sqrt(s * s + w * w);
    double k = s > 0 ? atan2(s, w) / s : 1.0 / n;
    out[0] = x * k, out[1] = y * k, out[2] = z * k;
}

/* exact exp of the float v in double */
static void ref_exp(qf_vec3 v, double out[4])
{
    double a = vec_norm_d(v);
    double k = a > 0 ? sin(a) / a : 1.0;
    out[0] = cos(a), out[1] = v.x * k, out[2] = v.y * k, out[3] = v.z * k;
}

static void test_product_identities(void **state)
{
    uint64_t rng = 1;
    for (int i = 0; i < 1000; i++) {
        qf_quat a = rand_quat(&rng), b = rand_quat(&rng), c = rand_quat(&rng);
        /* q q^-1 = 1 */
        qf_quat e = qf_quat_mul(a, qf_quat_conj(a));
        assert_true(max_diff4(e, QF_QUAT_IDENTITY) < 3e-7);
        /* between(a, b) = conj(a) b, and a between(a, b) = b */
        assert_true(max_diff4(qf_quat_between(a, b), qf_quat_mul(qf_quat_conj(a), b)) < 1e-6);
        assert_true(max_diff4(qf_quat_mul(a, qf_quat_between(a, b)), b) < 1e-6);
        /* associativity */
        qf_quat l = qf_quat_mul(qf_quat_mul(a, b), c), r = qf_quat_mul(a, qf_quat_mul(b, c));
        assert_true(max_diff4(l, r) < 1e-6);
        assert_float_equal(qf_quat_norm(a), 1.0f, 3e-7);
        assert_float_equal(qf_quat_dot(a, a), 1.0f, 5e-7);
    }
    /* Hamilton convention: i j = k */
    qf_quat i = {0, 1, 0, 0}, j = {0, 0, 1, 0};
    qf_quat k = qf_quat_mul(i, j);
    assert_true(max_diff4(k, (qf_quat){0, 0, 0, 1}) == 0.0);
}

static void test_log_accuracy_and_roundtrip(void **state)
{
    uint64_t rng = 2;
    double worst = 0.0;
    for (int i = 0; i < N_RANDOM; i++) {
        qf_quat q = rand_quat(&rng); /* any sign of w */
        qf_vec3 l = qf_quat_log(q);
        double r[3];
        ref_log(q, r);
        double e = fmax(fabs(l.x - r[0]), fmax(fabs(l.y - r[1]), fabs(l.z - r[2])));
        worst = fmax(worst, e);
        assert_true(vec_norm_d(l) <= PI_D / 2 + 1e-6);
        /* exp(log q) = q up to sign (log takes the shortest arc) */
        qf_quat back = qf_quat_exp(l);
        qf_quat qs = q.w < 0 ? qfi_scale(q, -1.0f) : q;
        assert_true(max_diff4(back, qs) < 5e-7);
    }
    assert_true(worst < 4e-7);
}

static void test_exp_log_roundtrip(void **state)
{
    uint64_t rng = 3;
    for (int i = 0; i < N_RANDOM; i++) {
        /* |v| < pi/2: log(exp v) = v */
        qf_quat d = rand_quat(&rng);
        double len = 0.9999 * (PI_D / 2) * tu_rand(&rng);
        double n = sqrt((double)d.x * d.x + d.y * d.y + d.z * d.z);
        qf_vec3 v = {(float)(d.x / n * len), (float)(d.y / n * len), (float)(d.z / n * len)};
        qf_vec3 back = qf_quat_log(qf_quat_exp(v));
        assert_true(max_diff3(back, v) < 4e-7);
    }
}

static void test_log_edge_cases(void **state)
{
    /* identity, exact zero vector part, negative identity */
    qf_vec3 l = qf_quat_log(QF_QUAT_IDENTITY);
    assert_true(l.x == 0 && l.y == 0 && l.z == 0);
    l = qf_quat_log((qf_quat){-1, 0, 0, 0});
    assert_true(l.x == 0 && l.y == 0 && l.z == 0);
    /* tiny and denormal vector parts: log q = v to full relative precision */
    const float tiny[] = {1e-7f, 1e-12f, 1e-20f, 1e-30f, 1e-38f, 1e-40f, 1e-45f};
    for (size_t i = 0; i < sizeof tiny / sizeof tiny[0]; i++) {
        qf_quat q = {1.0f, tiny[i], -0.5f * tiny[i], 0.25f * tiny[i]};
        l = qf_quat_log(q);
        assert_true(vec_finite(l));
        assert_float_equal(l.x, tiny[i], 1e-6 * tiny[i]);
        assert_float_equal(l.y, -0.5f * tiny[i], 1e-6 * tiny[i]);
        /* also through the kernel directly */
        qf_vec3 lk = qfi_log(q);
        assert_float_equal(lk.z, 0.25f * tiny[i], 1e-6 * tiny[i]);
        /* w < 0 flips to the shortest arc */
        l = qf_quat_log(qfi_scale(q, -1.0f));
        assert_float_equal(l.x, tiny[i], 1e-6 * tiny[i]);
    }
    /* half angle near pi/2 (rotation near 180 degrees), both signs of w */
    const float w_small[] = {0.0f, 1e-30f, 1e-7f, 1e-4f, -1e-7f, -1e-4f, -0.0f};
    for (size_t i = 0; i < sizeof w_small / sizeof w_small[0]; i++) {
        float sx = sqrtf(1.0f - w_small[i] * w_small[i]);
        qf_quat q = {w_small[i], 0.6f * sx, 0.8f * sx, 0.0f};
        double r[3];
        ref_log(q, r);
        l = qf_quat_log(q);
        assert_true(fabs(l.x - r[0]) < 3e-7 && fabs(l.y - r[1]) < 3e-7 && l.z == 0.0f);
        assert_true(vec_norm_d(l) <= PI_D / 2 + 3e-7);
    }
    /* scale invariance, including magnitudes whose squares overflow/underflow */
    qf_quat q = tu_axis_angle(1, 2, 3, 1.0);
    double r[3];
    ref_log(q, r);
    const float scales[] = {1e-30f, 1e-10f, 0.5f, 3.0f, 1e10f, 1e30f, -1e30f};
    for (size_t i = 0; i < sizeof scales / sizeof scales[0]; i++) {
        l = qf_quat_log(qfi_scale(q, scales[i]));
        assert_true(fabs(l.x - r[0]) < 3e-7 && fabs(l.y - r[1]) < 3e-7 && fabs(l.z - r[2]) < 3e-7);
    }
    /* bad input: zero, NaN, Inf give the zero vector */
    const qf_quat bad[] = {{0, 0, 0, 0}, {NAN, 0, 0, 0}, {1, INFINITY, 0, 0}, {1, 0, 0, -INFINITY}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        l = qf_quat_log(bad[i]);
        assert_true(l.x == 0 && l.y == 0 && l.z == 0);
    }
    /* the kernel alone stays finite on the zero quaternion and tiny w */
    assert_true(vec_finite(qfi_log((qf_quat){0, 0, 0, 0})));
    assert_true(vec_finite(qfi_log((qf_quat){1e-30f, 0, 0, 0})));
    assert_true(vec_finite(qfi_log((qf_quat){1e-30f, 1e-31f, 0, 0})));
}

static void test_exp_accuracy_whole_range(void **state)
{
    uint64_t rng = 4;
    double worst = 0.0, worst_norm = 0.0;
    for (int i = 0; i < N_RANDOM; i++) {
        qf_quat d = rand_quat(&rng);
        /* log-uniform |v| from 1e-9 to 1.6e7 */
        double len = pow(10.0, -9.0 + 16.2 * tu_rand(&rng));
        double n = sqrt((double)d.x * d.x + d.y * d.y + d.z * d.z);
        qf_vec3 v = {(float)(d.x / n * len), (float)(d.y / n * len), (float)(d.z / n * len)};
        qf_quat q = qf_quat_exp(v);
        double r[4];
        ref_exp(v, r);
        double e = fmax(fmax(fabs(q.w - r[0]), fabs(q.x - r[1])),
                        fmax(fabs(q.y - r[2]), fabs(q.z - r[3])));
        worst = fmax(worst, e);
        worst_norm = fmax(worst_norm, fabs(quat_norm_d(q) - 1.0));
    }
    assert_true(worst < 4e-7);
    assert_true(worst_norm < 1e-6);
}

static void test_exp_periodic_and_edges(void **state)
{
    /* exp is 2 pi periodic along the axis, exactly enough to be useful
     * far out: compare with the double reference of the same float */
    const float big[] = {3.2f, 10.0f, 100.0f, 6283.3f, 1e5f, 123456.7f, 1e6f, 16000000.0f};
    for (size_t i = 0; i < sizeof big / sizeof big[0]; i++) {
        for (int axis = 0; axis < 3; axis++) {
            qf_vec3 v = {0, 0, 0};
            ((float *)&v)[axis] = (axis == 1 ? -1.0f : 1.0f) * big[i];
            double r[4];
            ref_exp(v, r);
            qf_quat q = qf_quat_exp(v);
            assert_true(fabs(q.w - r[0]) < 3e-7);
            assert_true(fabs(((float *)&q)[axis + 1] - r[axis + 1]) < 3e-7);
        }
    }
    /* zero, tiny and denormal: (1, v) exactly */
    const float tiny[] = {0.0f, 1e-20f, 1e-38f, 1e-44f};
    for (size_t i = 0; i < sizeof tiny / sizeof tiny[0]; i++) {
        qf_quat q = qf_quat_exp((qf_vec3){tiny[i], -tiny[i], 2 * tiny[i]});
        assert_true(q.w == 1.0f && q.x == tiny[i] && q.y == -tiny[i] && q.z == 2 * tiny[i]);
    }
    /* huge arguments (and ones whose square overflows): finite unit output */
    const float huge[] = {16777216.0f, 1e8f, 1e19f, 1e20f, 1e30f, FLT_MAX};
    for (size_t i = 0; i < sizeof huge / sizeof huge[0]; i++) {
        qf_quat q = qf_quat_exp((qf_vec3){huge[i], huge[i], -huge[i]});
        assert_true(quat_finite(q));
        assert_float_equal(quat_norm_d(q), 1.0, 1e-6);
        q = qfi_exp((qf_vec3){huge[i], 0, 0});
        assert_true(quat_finite(q));
        assert_float_equal(quat_norm_d(q), 1.0, 1e-6);
    }
    /* NaN / Inf give the identity */
    qf_quat q = qf_quat_exp((qf_vec3){NAN, 0, 0});
    assert_true(max_diff4(q, QF_QUAT_IDENTITY) == 0.0);
    q = qf_quat_exp((qf_vec3){0, INFINITY, 0});
    assert_true(max_diff4(q, QF_QUAT_IDENTITY) == 0.0);
    /* quadrant boundaries: exp((k pi/2 + eps) x) for many k */
    for (int k = 1; k < 400; k++) {
        for (int s = -1; s <= 1; s++) {
            qf_vec3 v = {(float)(k * PI_D / 2 + s * 1e-3), 0, 0};
            double r[4];
            ref_exp(v, r);
            q = qf_quat_exp(v);
            assert_true(fabs(q.w - r[0]) < 3e-7 && fabs(q.x - r[1]) < 3e-7);
        }
    }
}

static void test_slerp(void **state)
{
    uint64_t rng = 5;
    for (int i = 0; i < 2000; i++) {
        qf_quat a = rand_quat(&rng), b = rand_quat(&rng);
        if (qf_quat_dot(a, b) < 0) b = qfi_scale(b, -1.0f);
        /* endpoints */
        assert_true(max_diff4(qf_quat_slerp(a, b, 0.0f), a) < 3e-7);
        assert_true(max_diff4(qf_quat_slerp(a, b, 1.0f), b) < 1e-6);
        /* midpoint: equal angles to both ends, half the total */
        qf_quat m = qf_quat_slerp(a, b, 0.5f);
        double ab = tu_angle(a, b);
        assert_true(fabs(tu_angle(a, m) - ab / 2) < 2e-6);
        assert_true(fabs(tu_angle(m, b) - ab / 2) < 2e-6);
        /* extrapolation along the same geodesic: slerp(a, b, 2) = b a^-1 b */
        qf_quat e2 = qf_quat_slerp(a, b, 2.0f);
        qf_quat ref2 = qf_quat_mul(b, qf_quat_between(a, b));
        assert_true(tu_angle(e2, ref2) < 3e-6);
        /* shortest arc: -b gives the same path */
        qf_quat m2 = qf_quat_slerp(a, qfi_scale(b, -1.0f), 0.5f);
        assert_true(tu_angle(m, m2) < 1e-6);
        assert_float_equal(quat_norm_d(qf_quat_slerp(a, b, -3.7f)), 1.0, 3e-7);
    }
    /* known case: identity to 90 degrees about z, t = 1/3 gives 30 degrees */
    qf_quat b = tu_axis_angle(0, 0, 1, PI_D / 2);
    qf_quat s = qf_quat_slerp(QF_QUAT_IDENTITY, b, 1.0f / 3.0f);
    assert_true(tu_angle(s, tu_axis_angle(0, 0, 1, PI_D / 6)) < 1e-6);
    /* huge t stays unit and finite */
    s = qf_quat_slerp(QF_QUAT_IDENTITY, b, 1e30f);
    assert_true(quat_finite(s));
    assert_float_equal(quat_norm_d(s), 1.0, 1e-6);
    /* non-unit inputs are normalised */
    s = qf_quat_slerp(qfi_scale(QF_QUAT_IDENTITY, 3.0f), qfi_scale(b, 0.2f), 0.5f);
    assert_true(tu_angle(s, tu_axis_angle(0, 0, 1, PI_D / 4)) < 1e-6);
    /* bad input: invalid a gives identity, invalid b or t gives a */
    s = qf_quat_slerp((qf_quat){NAN, 0, 0, 0}, b, 0.5f);
    assert_true(max_diff4(s, QF_QUAT_IDENTITY) == 0.0);
    qf_quat a = tu_axis_angle(1, 0, 0, 0.3);
    assert_true(max_diff4(qf_quat_slerp(a, (qf_quat){0, 0, 0, 0}, 0.5f), a) < 1e-7);
    assert_true(max_diff4(qf_quat_slerp(a, b, NAN), a) < 1e-7);
    assert_true(max_diff4(qf_quat_slerp(a, b, INFINITY), a) < 1e-7);
}

static void test_angle(void **state)
{
    uint64_t rng = 6;
    for (int i = 0; i < N_RANDOM; i++) {
        qf_quat a = rand_quat(&rng), b = rand_quat(&rng);
        /* reference: 2 atan2(|vec|, |w|) of a^-1 b in double */
        double w = (double)a.w * b.w + (double)a.x * b.x + (double)a.y * b.y + (double)a.z * b.z;
        double x = (double)a.w * b.x - (double)a.x * b.w - (double)a.y * b.z + (double)a.z * b.y;
        double y = (double)a.w * b.y + (double)a.x * b.z - (double)a.y * b.w - (double)a.z * b.x;
        double z = (double)a.w * b.z - (double)a.x * b.y + (double)a.y * b.x - (double)a.z * b.w;
        double ref = 2.0 * atan2(sqrt(x * x + y * y + z * z), fabs(w));
        float ang = qf_quat_angle(a, b);
        assert_true(fabs(ang - ref) < 1e-6);
        assert_true(ang >= 0.0f && ang <= (float)PI_D);
        /* q ~ -q */
        assert_true(fabsf(qf_quat_angle(a, qfi_scale(b, -1.0f)) - ang) < 1e-6f);
    }
    /* tiny angles are resolved (acos would give 0 below ~3e-4 rad), down to
     * where the squares of the components leave the normal float range */
    const double tiny[] = {1e-3, 1e-5, 1e-7, 1e-9, 1e-12, 1e-15, 1e-18};
    for (size_t i = 0; i < sizeof tiny / sizeof tiny[0]; i++) {
        qf_quat b = tu_axis_angle(1, 1, 0, tiny[i]);
        assert_float_equal(qf_quat_angle(QF_QUAT_IDENTITY, b), tiny[i], 1e-6 * tiny[i]);
    }
    assert_true(qf_quat_angle(QF_QUAT_IDENTITY, QF_QUAT_IDENTITY) == 0.0f);
    assert_float_equal(qf_quat_angle(QF_QUAT_IDENTITY, (qf_quat){0, 0, 1, 0}), PI_D, 3e-7);
    /* scale invariant; invalid input gives pi */
    qf_quat b = tu_axis_angle(0, 1, 0, 0.7);
    assert_float_equal(qf_quat_angle(qfi_scale(QF_QUAT_IDENTITY, 1e30f), qfi_scale(b, 1e-30f)), 0.7,
                       1e-6);
    assert_float_equal(qf_quat_angle((qf_quat){NAN, 0, 0, 0}, b), PI_D, 1e-6);
    assert_float_equal(qf_quat_angle(b, (qf_quat){0, 0, 0, 0}), PI_D, 1e-6);
    assert_float_equal(qf_quat_angle(b, (qf_quat){1, INFINITY, 0, 0}), PI_D, 1e-6);
}

static void test_continuous(void **state)
{
    qf_quat prev = tu_axis_angle(0, 0, 1, 0.2), q = tu_axis_angle(0, 0, 1, 0.3);
    assert_true(max_diff4(qf_quat_continuous(prev, q), q) == 0.0);
    qf_quat nq = qfi_scale(q, -1.0f);
    assert_true(max_diff4(qf_quat_continuous(prev, nq), q) == 0.0);
    /* the representative nearer prev: |q - prev|^2 <= 2 */
    uint64_t rng = 7;
    for (int i = 0; i < 1000; i++) {
        qf_quat a = rand_quat(&rng), b = rand_quat(&rng);
        qf_quat c = qf_quat_continuous(a, b);
        assert_true(qf_quat_dot(a, c) >= 0.0f);
        assert_true(tu_angle(b, c) < 1e-6);
    }
    assert_true(max_diff4(qf_quat_continuous(prev, (qf_quat){NAN, 0, 0, 0}), QF_QUAT_IDENTITY) ==
                0.0);
}

/* row-major 3x3 times vector */
static qf_vec3 mat_vec(const float m[9], qf_vec3 v)
{
    return (qf_vec3){m[0] * v.x + m[1] * v.y + m[2] * v.z, m[3] * v.x + m[4] * v.y + m[5] * v.z,
                     m[6] * v.x + m[7] * v.y + m[8] * v.z};
}

static void test_rotate(void **state)
{
    /* 90 degrees about z maps x to y */
    qf_vec3 r = qf_quat_rotate(tu_axis_angle(0, 0, 1, PI_D / 2), (qf_vec3){1, 0, 0});
    assert_true(max_diff3(r, (qf_vec3){0, 1, 0}) < 1e-7);
    uint64_t rng = 8;
    for (int i = 0; i < 2000; i++) {
        qf_quat q = rand_quat(&rng);
        qf_vec3 v = {(float)tu_rand(&rng) - 0.5f, (float)tu_rand(&rng),
                     -3.0f * (float)tu_rand(&rng)};
        /* q v q* computed with quaternion products */
        qf_quat pv = qf_quat_mul(qf_quat_mul(q, (qf_quat){0, v.x, v.y, v.z}), qf_quat_conj(q));
        r = qf_quat_rotate(q, v);
        assert_true(max_diff3(r, (qf_vec3){pv.x, pv.y, pv.z}) < 3e-6);
        /* and with the matrix */
        float m[9];
        qf_quat_to_matrix(q, m);
        assert_true(max_diff3(r, mat_vec(m, v)) < 3e-6);
        /* non-unit q rotates by q/|q| */
        assert_true(max_diff3(qf_quat_rotate(qfi_scale(q, 7.0f), v), r) < 3e-6);
    }
    qf_vec3 v = {1, 2, 3};
    assert_true(max_diff3(qf_quat_rotate((qf_quat){NAN, 0, 0, 0}, v), v) == 0.0);
    assert_true(max_diff3(qf_quat_rotate((qf_quat){0, 0, 0, 0}, v), v) == 0.0);
    r = qf_quat_rotate(QF_QUAT_IDENTITY, (qf_vec3){NAN, 0, 0});
    assert_true(r.x == 0 && r.y == 0 && r.z == 0);
}

static void check_matrix_roundtrip(qf_quat q, double tol)
{
    float m[9], m4[12];
    qf_quat_to_matrix(q, m);
    qf_quat back;
    assert_int_equal(qf_quat_from_matrix(m, 3, &back), QF_OK);
    assert_true(back.w >= 0.0f);
    assert_float_equal(quat_norm_d(back), 1.0, 3e-7);
    assert_true(tu_angle(back, q) < tol);
    /* the same block inside a row-major 3x4 [R | t] */
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++)
            m4[4 * i + j] = m[3 * i + j];
        m4[4 * i + 3] = 1e6f * (float)(i + 1); /* translation: ignored */
    }
    qf_quat back4;
    assert_int_equal(qf_quat_from_matrix(m4, 4, &back4), QF_OK);
    assert_true(max_diff4(back, back4) == 0.0);
}

static void test_matrix_roundtrip(void **state)
{
    uint64_t rng = 9;
    for (int i = 0; i < N_RANDOM; i++)
        check_matrix_roundtrip(rand_quat(&rng), 1e-6);
    /* 180 degrees about each axis and diagonal axes, and near-180 */
    const double axes[][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1},  {1, 1, 0}, {1, -1, 0}, {0, 1, 1},
                              {1, 0, 1}, {1, 1, 1}, {-1, 1, 1}, {1, 2, 3}, {0, -1, 1}, {1, 0, -1}};
    for (size_t i = 0; i < sizeof axes / sizeof axes[0]; i++) {
        check_matrix_roundtrip(tu_axis_angle(axes[i][0], axes[i][1], axes[i][2], PI_D), 1e-6);
        check_matrix_roundtrip(tu_axis_angle(axes[i][0], axes[i][1], axes[i][2], PI_D - 1e-4),
                               1e-6);
        check_matrix_roundtrip(tu_axis_angle(axes[i][0], axes[i][1], axes[i][2], PI_D / 2), 1e-6);
        check_matrix_roundtrip(tu_axis_angle(axes[i][0], axes[i][1], axes[i][2], 1e-6), 1e-6);
    }
    check_matrix_roundtrip(QF_QUAT_IDENTITY, 1e-7);
    /* exact 180 about x: diag(1, -1, -1) */
    const float rx[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};
    qf_quat q;
    assert_int_equal(qf_quat_from_matrix(rx, 3, &q), QF_OK);
    assert_true(fabsf(q.x) == 1.0f && q.w == 0.0f && q.y == 0.0f && q.z == 0.0f);
    /* known matrix: 90 degrees about z */
    const float rz[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
    assert_int_equal(qf_quat_from_matrix(rz, 3, &q), QF_OK);
    assert_true(tu_angle(q, tu_axis_angle(0, 0, 1, PI_D / 2)) < 1e-7);
    assert_true(q.w > 0 && q.z > 0);
    /* to_matrix of a non-unit q is the matrix of q/|q|; bad q the identity */
    float m1[9], m2[9];
    qf_quat a = tu_axis_angle(3, -1, 2, 2.0);
    qf_quat_to_matrix(a, m1);
    qf_quat_to_matrix(qfi_scale(a, -1e25f), m2);
    for (int i = 0; i < 9; i++)
        assert_float_equal(m1[i], m2[i], 1e-6);
    qf_quat_to_matrix((qf_quat){NAN, 0, 0, 0}, m2);
    const float id[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    assert_memory_equal(m2, id, sizeof id);
    qf_quat_to_matrix((qf_quat){0, 0, 0, 0}, m2);
    assert_memory_equal(m2, id, sizeof id);
    qf_quat_to_matrix(a, NULL); /* no crash */
}

static void test_from_matrix_bad_input(void **state)
{
    float m[9];
    qf_quat q;
    qf_quat_to_matrix(tu_axis_angle(1, 2, 3, 0.8), m);
    /* nearly orthonormal (within 1e-2) is accepted and normalised */
    float near[9];
    for (int i = 0; i < 9; i++)
        near[i] = 1.002f * m[i];
    assert_int_equal(qf_quat_from_matrix(near, 3, &q), QF_OK);
    assert_float_equal(quat_norm_d(q), 1.0, 3e-7);
    assert_true(tu_angle(q, tu_axis_angle(1, 2, 3, 0.8)) < 1e-5);
    /* NaN / Inf anywhere in the block */
    for (int k = 0; k < 9; k++) {
        float bad[9];
        memcpy(bad, m, sizeof bad);
        bad[k] = (k & 1) ? INFINITY : NAN;
        q = (qf_quat){5, 5, 5, 5};
        assert_int_equal(qf_quat_from_matrix(bad, 3, &q), QF_REJECT_NONFINITE);
        assert_true(max_diff4(q, QF_QUAT_IDENTITY) == 0.0);
    }
    /* scaled, skewed, reflected, zero, huge */
    float bad[9];
    for (int i = 0; i < 9; i++)
        bad[i] = 1.05f * m[i];
    assert_int_equal(qf_quat_from_matrix(bad, 3, &q), QF_REJECT_NONUNIT);
    memcpy(bad, m, sizeof bad);
    bad[1] += 0.05f;
    assert_int_equal(qf_quat_from_matrix(bad, 3, &q), QF_REJECT_NONUNIT);
    for (int i = 0; i < 9; i++)
        bad[i] = -m[i]; /* det = -1 */
    assert_int_equal(qf_quat_from_matrix(bad, 3, &q), QF_REJECT_NONUNIT);
    const float mirror[9] = {1, 0, 0, 0, 1, 0, 0, 0, -1};
    assert_int_equal(qf_quat_from_matrix(mirror, 3, &q), QF_REJECT_NONUNIT);
    memset(bad, 0, sizeof bad);
    assert_int_equal(qf_quat_from_matrix(bad, 3, &q), QF_REJECT_NONUNIT);
    for (int i = 0; i < 9; i++)
        bad[i] = 1e30f * m[i];
    assert_int_equal(qf_quat_from_matrix(bad, 3, &q), QF_REJECT_NONUNIT);
    assert_true(max_diff4(q, QF_QUAT_IDENTITY) == 0.0);
    /* arguments */
    assert_int_equal(qf_quat_from_matrix(NULL, 3, &q), QF_ERR_NULL);
    assert_int_equal(qf_quat_from_matrix(m, 3, NULL), QF_ERR_NULL);
    assert_int_equal(qf_quat_from_matrix(m, 5, &q), QF_ERR_PARAM);
    assert_int_equal(qf_quat_from_matrix(m, 0, &q), QF_ERR_PARAM);
}

static void test_normalize(void **state)
{
    qf_quat q;
    assert_int_equal(qf_quat_normalize((qf_quat){2, 0, 0, 0}, &q), QF_OK);
    assert_true(max_diff4(q, QF_QUAT_IDENTITY) == 0.0);
    assert_int_equal(qf_quat_normalize((qf_quat){1e30f, 1e30f, 0, 0}, &q), QF_OK);
    assert_float_equal(q.w, (float)SQRT1_2_D, 1e-7);
    assert_int_equal(qf_quat_normalize((qf_quat){0, 0, 0, 0}, &q), QF_REJECT_ZERO);
    assert_int_equal(qf_quat_normalize((qf_quat){NAN, 0, 0, 0}, &q), QF_REJECT_NONFINITE);
    assert_true(max_diff4(q, QF_QUAT_IDENTITY) == 0.0);
    assert_int_equal(qf_quat_normalize(QF_QUAT_IDENTITY, NULL), QF_ERR_NULL);
}

/* the inline kernels used by the filters agree with the public API */
static void test_kernels_match_api(void **state)
{
    uint64_t rng = 10;
    for (int i = 0; i < 2000; i++) {
        qf_quat a = rand_quat(&rng), b = rand_quat(&rng);
        float t = (float)(4.0 * tu_rand(&rng) - 2.0);
        /* the API normalises its inputs first: an ulp of difference there,
         * carried by t along the arc */
        assert_true(max_diff4(qfi_slerp(a, b, t), qf_quat_slerp(a, b, t)) < 3e-7 * (1 + fabsf(t)));
        /* the API prescales its inputs, so the two round differently; each is
         * within 1e-6 of the double reference (test_angle) */
        assert_true(fabsf(qfi_angle(a, b) - qf_quat_angle(a, b)) < 1e-6f);
        assert_true(fabsf(qfi_atan2_pos(a.x * a.x, b.y * b.y) -
                          (float)atan2((double)(a.x * a.x), (double)(b.y * b.y))) < 3e-7f);
    }
    assert_true(qfi_atan2_pos(0.0f, 0.0f) == 0.0f);
    assert_float_equal(qfi_atan2_pos(1.0f, 0.0f), PI_D / 2, 1e-7);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_product_identities),
        cmocka_unit_test(test_log_accuracy_and_roundtrip),
        cmocka_unit_test(test_exp_log_roundtrip),
        cmocka_unit_test(test_log_edge_cases),
        cmocka_unit_test(test_exp_accuracy_whole_range),
        cmocka_unit_test(test_exp_periodic_and_edges),
        cmocka_unit_test(test_slerp),
        cmocka_unit_test(test_angle),
        cmocka_unit_test(test_continuous),
        cmocka_unit_test(test_rotate),
        cmocka_unit_test(test_matrix_roundtrip),
        cmocka_unit_test(test_from_matrix_bad_input),
        cmocka_unit_test(test_normalize),
        cmocka_unit_test(test_kernels_match_api),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
