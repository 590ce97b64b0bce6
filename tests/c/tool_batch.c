/* SPDX-License-Identifier: MIT */
/* Test-only shim (not part of the library): array versions of the public
 * quaternion functions, so the Python oracle tests can check 10^6 points
 * per function without a ctypes call per point. Arrays are row-major,
 * quaternions scalar-first (n x 4), vectors n x 3, matrices n x 9. */
#include <stddef.h>

#include "qfilter/quat.h"

static qf_quat load_quat(const float *p)
{
    qf_quat q = {p[0], p[1], p[2], p[3]};
    return q;
}

static qf_vec3 load_vec3(const float *p)
{
    qf_vec3 v = {p[0], p[1], p[2]};
    return v;
}

static void store_quat(float *p, qf_quat q) { p[0] = q.w, p[1] = q.x, p[2] = q.y, p[3] = q.z; }
static void store_vec3(float *p, qf_vec3 v) { p[0] = v.x, p[1] = v.y, p[2] = v.z; }

void qf_batch_log(const float *q, float *out, size_t n)
{
    for (size_t i = 0; i < n; i++)
        store_vec3(out + 3 * i, qf_quat_log(load_quat(q + 4 * i)));
}

void qf_batch_exp(const float *v, float *out, size_t n)
{
    for (size_t i = 0; i < n; i++)
        store_quat(out + 4 * i, qf_quat_exp(load_vec3(v + 3 * i)));
}

void qf_batch_mul(const float *a, const float *b, float *out, size_t n)
{
    for (size_t i = 0; i < n; i++)
        store_quat(out + 4 * i, qf_quat_mul(load_quat(a + 4 * i), load_quat(b + 4 * i)));
}

void qf_batch_slerp(const float *a, const float *b, const float *t, float *out, size_t n)
{
    for (size_t i = 0; i < n; i++)
        store_quat(out + 4 * i, qf_quat_slerp(load_quat(a + 4 * i), load_quat(b + 4 * i), t[i]));
}

void qf_batch_angle(const float *a, const float *b, float *out, size_t n)
{
    for (size_t i = 0; i < n; i++)
        out[i] = qf_quat_angle(load_quat(a + 4 * i), load_quat(b + 4 * i));
}

void qf_batch_rotate(const float *q, const float *v, float *out, size_t n)
{
    for (size_t i = 0; i < n; i++)
        store_vec3(out + 3 * i, qf_quat_rotate(load_quat(q + 4 * i), load_vec3(v + 3 * i)));
}

void qf_batch_to_matrix(const float *q, float *out, size_t n)
{
    for (size_t i = 0; i < n; i++)
        qf_quat_to_matrix(load_quat(q + 4 * i), out + 9 * i);
}

/* m: n matrices of 3 rows of row_stride floats each (3 * row_stride per
 * matrix); status[i] receives the qf_status */
void qf_batch_from_matrix(const float *m, int row_stride, float *out, int *status, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        qf_quat q;
        status[i] = (int)qf_quat_from_matrix(m + (size_t)(3 * row_stride) * i, row_stride, &q);
        store_quat(out + 4 * i, q);
    }
}
