/* SPDX-License-Identifier: MIT */
/*
 * qf_chain_run: qf_chain_step over an array of samples in one call, for
 * bindings (host_tools/qfilter/binding.py) that would otherwise pay a
 * foreign-function call per sample. The outputs are qf_chain_step's, sample
 * by sample: nothing here filters.
 */
#include "qfilter/chain.h"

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
