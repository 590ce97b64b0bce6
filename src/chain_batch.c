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

/* Samples are converted, filtered and written back a block at a time. Not
 * one at a time: a sample written as seven scalar stores just before the
 * step reads it as vectors defeats the CPU's store-to-load forwarding, which
 * cost 26 ns a sample on x86 (more than the whole "none" step, make bench);
 * a block has left the store buffer by the time it is read. */
enum { RUN_BLOCK = 16 };

qf_status qf_chain_run_f64(qf_chain *ch, size_t n, const int64_t *t_ns, const double *q,
                           const double *p, const uint32_t *flags, double *q_out, double *p_out,
                           qf_status *status)
{
    if (!ch || (n && (!t_ns || !q || !q_out || !status || (p && !p_out)))) return QF_ERR_NULL;
    const uint32_t default_flags = p ? (uint32_t)QF_SAMPLE_POSITION : 0u;
    qf_sample s[RUN_BLOCK];
    qf_pose o[RUN_BLOCK];
    for (size_t base = 0; base < n; base += RUN_BLOCK) {
        const size_t m = n - base < RUN_BLOCK ? n - base : RUN_BLOCK;
        for (size_t j = 0; j < m; j++) {
            const size_t i = base + j;
            const double *qi = q + 4 * i;
            s[j].t_ns = t_ns[i];
            s[j].q.w = to_float(qi[0]);
            s[j].q.x = to_float(qi[1]);
            s[j].q.y = to_float(qi[2]);
            s[j].q.z = to_float(qi[3]);
            s[j].p.x = p ? to_float(p[3 * i]) : 0.0f;
            s[j].p.y = p ? to_float(p[3 * i + 1]) : 0.0f;
            s[j].p.z = p ? to_float(p[3 * i + 2]) : 0.0f;
            s[j].flags = flags ? flags[i] : default_flags;
        }
        size_t done = 0;
        qf_status error = QF_OK;
        for (; done < m; done++) {
            const qf_status st = qf_chain_step(ch, &s[done], &o[done]);
            if (qf_status_is_error(st)) {
                error = st; /* the samples before it are written, as one by one */
                break;
            }
            status[base + done] = st;
        }
        for (size_t j = 0; j < done; j++) {
            const size_t i = base + j;
            q_out[4 * i] = o[j].q.w;
            q_out[4 * i + 1] = o[j].q.x;
            q_out[4 * i + 2] = o[j].q.y;
            q_out[4 * i + 3] = o[j].q.z;
            if (p_out) {
                p_out[3 * i] = o[j].p.x;
                p_out[3 * i + 1] = o[j].p.y;
                p_out[3 * i + 2] = o[j].p.z;
            }
        }
        if (error != QF_OK) return error;
    }
    return QF_OK;
}
