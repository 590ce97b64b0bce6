/* SPDX-License-Identifier: MIT */
#include "qfilter/kernel.h"
#include "qfilter/fir.h"

#include <math.h>
#include <string.h>

#include "parse.h"

qf_status qf_kernel_binomial(int order, float *a, int cap)
{
    if (!a) return QF_ERR_NULL;
    if (order < 0 || order >= cap || order + 1 > QF_MAX_TAPS) return QF_ERR_PARAM;
    /* Pascal's rule in place, in double: C(32, 16) needs more than float's
     * 24-bit mantissa to be built exactly (§4.2.2: Pascal's triangle) */
    double row[QF_MAX_TAPS];
    for (int k = 0; k <= order; k++)
        row[k] = 1.0;
    for (int r = 1; r <= order; r++)
        for (int k = r - 1; k >= 1; k--)
            row[k] += row[k - 1];
    double scale = ldexp(1.0, -order);
    for (int k = 0; k <= order; k++)
        a[k] = (float)(row[k] * scale);
    return QF_OK;
}

qf_status qf_kernel_truncate(const float *a, int len, int keep, float *out)
{
    if (!a || !out) return QF_ERR_NULL;
    if (len < 1 || len > QF_MAX_TAPS || keep < 1 || keep > len) return QF_ERR_PARAM;
    double sum = 0.0, mag = 0.0;
    for (int k = 0; k < keep; k++) {
        if (!isfinite(a[k])) return QF_ERR_PARAM;
        sum += a[k];
        mag += fabs(a[k]);
    }
    /* a kernel that sums to (nearly) zero has no scale that makes it
     * affine-invariant (eq. 3.7 needs sum a_m = 1) */
    if (!(fabs(sum) > 1e-6 * mag)) return QF_ERR_PARAM;
    for (int k = 0; k < keep; k++)
        out[k] = (float)(a[k] / sum);
    return QF_OK;
}

qf_status qf_kernel_asymmetric_binomial(int k, float *a, int cap, int *future)
{
    if (!a || !future) return QF_ERR_NULL;
    if (k < 2 || k % 2 != 0 || k + 1 > cap) return QF_ERR_PARAM;
    int order = 3 * k / 2;
    float full[QF_MAX_TAPS];
    qf_status st = qf_kernel_binomial(order, full, QF_MAX_TAPS);
    if (st != QF_OK) return st;
    st = qf_kernel_truncate(full, order + 1, k + 1, a);
    if (st != QF_OK) return st;
    /* centre of the order-o kernel: tap ceil(o/2), the symmetric rule of
     * qf_kernel_window; the kept taps end k - ceil(o/2) taps after it */
    *future = k - (order + 1) / 2;
    return QF_OK;
}

qf_status qf_kernel_window(const float *kernel, int length, int future, float *a, int *past,
                           int *future_taps)
{
    if (!kernel || !a || !past || !future_taps) return QF_ERR_NULL;
    if (length < 1 || length > QF_MAX_TAPS) return QF_ERR_PARAM;
    if (future < -1 || future >= length) return QF_ERR_PARAM;
    float scaled[QF_MAX_TAPS];
    qf_status st = qf_kernel_truncate(kernel, length, length, scaled);
    if (st != QF_OK) return st;
    int r = future == -1 ? (length - 1) / 2 : future;
    memcpy(a, scaled, (size_t)length * sizeof *a);
    *past = length - 1 - r;
    *future_taps = r;
    return QF_OK;
}

qf_status qf_kernel_offset_mask(const float *a, int past, int future_taps, float *b)
{
    if (!a || !b) return QF_ERR_NULL;
    if (past < 0 || future_taps < 0 || past + future_taps + 1 > QF_MAX_TAPS) return QF_ERR_PARAM;
    /* eq. 3.10, with a_m at a[m + L] and b_m at b[m + L]: past side is the
     * negated running sum from the oldest tap, future side the running sum
     * from the newest tap (fig. 3.3) */
    float run = 0.0f;
    for (int m = -past; m <= -1; m++) {
        run += a[m + past];
        b[m + past] = -run;
    }
    run = 0.0f;
    for (int m = future_taps - 1; m >= 0; m--) {
        run += a[m + 1 + past];
        b[m + past] = run;
    }
    return QF_OK;
}

qf_status qf_kernel_set(float *kernel, int *length, int *future, const char *key, const char *value)
{
    if (!kernel || !length || !future || !key || !value) return QF_ERR_NULL;
    float taps[QF_MAX_TAPS];
    int n = 0, v = 0;
    if (qfp_eq(key, "kernel")) {
        if (qfp_float_list(value, taps, QF_MAX_TAPS, &n) != QF_OK) return QF_ERR_PARAM;
        memcpy(kernel, taps, (size_t)n * sizeof *kernel);
        *length = n;
        return QF_OK;
    }
    if (qfp_eq(key, "future")) {
        if (qfp_int(value, &v) != QF_OK || v < -1 || v >= QF_MAX_TAPS) return QF_ERR_PARAM;
        *future = v;
        return QF_OK;
    }
    if (qfp_eq(key, "binomial")) {
        if (qfp_int(value, &v) != QF_OK) return QF_ERR_PARAM;
        if (qf_kernel_binomial(v, taps, QF_MAX_TAPS) != QF_OK) return QF_ERR_PARAM;
        memcpy(kernel, taps, (size_t)(v + 1) * sizeof *kernel);
        *length = v + 1;
        *future = -1;
        return QF_OK;
    }
    if (qfp_eq(key, "asymmetric")) {
        int r = 0;
        if (qfp_int(value, &v) != QF_OK) return QF_ERR_PARAM;
        if (qf_kernel_asymmetric_binomial(v, taps, QF_MAX_TAPS, &r) != QF_OK) return QF_ERR_PARAM;
        memcpy(kernel, taps, (size_t)(v + 1) * sizeof *kernel);
        *length = v + 1;
        *future = r;
        return QF_OK;
    }
    return QF_ERR_PARAM;
}

qf_status qf_fir_set(qf_fir_settings *s, const char *key, const char *value)
{
    if (!s) return QF_ERR_NULL;
    return qf_kernel_set(s->kernel, &s->length, &s->future, key, value);
}
