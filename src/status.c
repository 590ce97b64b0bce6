/* SPDX-License-Identifier: MIT */
#include "qfilter/types.h"

const char *qf_status_str(qf_status s)
{
    switch (s) {
    case QF_OK:
        return "ok";
    case QF_WARMUP:
        return "warmup";
    case QF_RESET_JUMP:
        return "reset_jump";
    case QF_RESET_GAP:
        return "reset_gap";
    case QF_REJECT_NONFINITE:
        return "reject_nonfinite";
    case QF_REJECT_ZERO:
        return "reject_zero";
    case QF_REJECT_NONUNIT:
        return "reject_nonunit";
    case QF_REJECT_TIME:
        return "reject_time";
    case QF_REJECT_LOST:
        return "reject_lost";
    case QF_ERR_NULL:
        return "err_null";
    case QF_ERR_PARAM:
        return "err_param";
    case QF_ERR_ABI:
        return "err_abi";
    }
    return "unknown";
}

int qf_status_is_reject(qf_status s) { return s >= QF_REJECT_NONFINITE && s <= QF_REJECT_LOST; }
int qf_status_is_error(qf_status s)
{
    return s == QF_ERR_NULL || s == QF_ERR_PARAM || s == QF_ERR_ABI;
}
int qf_status_is_reset(qf_status s) { return s == QF_RESET_JUMP || s == QF_RESET_GAP; }
