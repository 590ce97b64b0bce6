/* Public quaternion API: thin exported wrappers around the inlined kernels
 * of quat_inline.h (filters use those directly). */
#include "qfilter/quat.h"

#include "quat_inline.h"

qf_quat qf_quat_mul(qf_quat a, qf_quat b) { return qfi_mul(a, b); }
qf_quat qf_quat_conj(qf_quat q) { return qfi_conj(q); }
qf_quat qf_quat_between(qf_quat a, qf_quat b) { return qfi_between(a, b); }
float qf_quat_dot(qf_quat a, qf_quat b) { return qfi_dot(a, b); }
float qf_quat_norm(qf_quat q) { return sqrtf(qfi_dot(q, q)); }

qf_status qf_quat_normalize(qf_quat q, qf_quat *out)
{
    if (!out) return QF_ERR_NULL;
    *out = QF_QUAT_IDENTITY;
    if (!(isfinite(q.w) && isfinite(q.x) && isfinite(q.y) && isfinite(q.z))) return QF_REJECT_NONFINITE;
    /* scale first so huge or tiny components neither overflow nor underflow */
    float m = fmaxf(fmaxf(fabsf(q.w), fabsf(q.x)), fmaxf(fabsf(q.y), fabsf(q.z)));
    if (m < 1e-12f) return QF_REJECT_ZERO;
    q = qfi_scale(q, 1.0f / m);
    *out = qfi_scale(q, 1.0f / sqrtf(qfi_dot(q, q)));
    return QF_OK;
}

qf_vec3 qf_quat_log(qf_quat q) { return qfi_log(q); }
qf_quat qf_quat_exp(qf_vec3 v) { return qfi_exp(v); }
