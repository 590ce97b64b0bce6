/* SPDX-License-Identifier: MIT */
#include "qfilter/version.h"

const char *qf_version(void) { return QF_VERSION_STRING; }
int qf_abi_version(void) { return QF_ABI_VERSION; }
int qf_max_taps(void) { return QF_MAX_TAPS; }
int qf_max_trace(void) { return QF_MAX_TRACE; }

qf_status qf_abi_check_(int abi_version, int max_taps, int max_trace)
{
    return abi_version == QF_ABI_VERSION && max_taps == QF_MAX_TAPS && max_trace == QF_MAX_TRACE
               ? QF_OK
               : QF_ERR_ABI;
}
