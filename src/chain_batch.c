/* SPDX-License-Identifier: MIT */
/*
 * qf_chain_run: qf_chain_step over an array of samples in one call, for
 * bindings (host_tools/qfilter/binding.py) that would otherwise pay a
 * foreign-function call per sample. The outputs are qf_chain_step's, sample
 * by sample: nothing here filters.
 */
#include "qfilter/chain.h"

#include <math.h>

qf_status qf_chain_run(qf_chain *ch, const qf_sample *in, size_t n, qf_pose *out, qf_status *status)
{
    if (!ch || (n && (!in || !out || !status))) return QF_ERR_NULL;
    for (size_t i = 0; i < n; i++) {
        const qf_status st = qf_chain_step(ch, &in[i], &out[i]);
        if (qf_status_is_error(st)) return st;
        status[i] = st;
    }
    return QF_OK;
}

/* A double as a C cast to float rounds it, but without the undefined
 * behaviour of a cast out of float's range (C99 6.3.1.5): beyond the
 * largest double that rounds to FLT_MAX it is an infinity, as IEEE 754
 * round-to-nearest gives (numpy's astype(float32) too). NaN stays NaN. */
static float to_float(double v)
{
    const double overflow = 3.4028235677973366e38; /* FLT_MAX + half an ulp */
    if (v >= overflow) return HUGE_VALF;
    if (v <= -overflow) return -HUGE_VALF;
    return (float)v;
}

qf_status qf_chain_run_f64(qf_chain *ch, size_t n, const int64_t *t_ns, const double *q,
                           const double *p, const uint32_t *flags, double *q_out, double *p_out,
                           qf_status *status)
{
    if (!ch || (n && (!t_ns || !q || !q_out || !status || (p && !p_out)))) return QF_ERR_NULL;
    for (size_t i = 0; i < n; i++) {
        const double *qi = q + 4 * i;
        qf_sample s;
        qf_pose o;
        s.t_ns = t_ns[i];
        s.q.w = to_float(qi[0]);
        s.q.x = to_float(qi[1]);
        s.q.y = to_float(qi[2]);
        s.q.z = to_float(qi[3]);
        s.p.x = p ? to_float(p[3 * i]) : 0.0f;
        s.p.y = p ? to_float(p[3 * i + 1]) : 0.0f;
        s.p.z = p ? to_float(p[3 * i + 2]) : 0.0f;
        s.flags = flags ? flags[i] : (p ? (uint32_t)QF_SAMPLE_POSITION : 0u);
        const qf_status st = qf_chain_step(ch, &s, &o);
        if (qf_status_is_error(st)) return st;
        status[i] = st;
        q_out[4 * i] = o.q.w;
        q_out[4 * i + 1] = o.q.x;
        q_out[4 * i + 2] = o.q.y;
        q_out[4 * i + 3] = o.q.z;
        if (p_out) {
            p_out[3 * i] = o.p.x;
            p_out[3 * i + 1] = o.p.y;
            p_out[3 * i + 2] = o.p.z;
        }
    }
    return QF_OK;
}
