/* SPDX-License-Identifier: MIT */
/* The identity filter: the guard alone (validation, sign continuity,
 * resets). Useful as the "raw" stream and as a reference for lag. */
#ifndef QFILTER_NONE_H
#define QFILTER_NONE_H

#include "qfilter/guard.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct qf_none_settings {
    qf_guard_settings guard;
} qf_none_settings;

extern const qf_none_settings qf_none_defaults;

typedef struct qf_none {
    qf_guard guard;
    qf_pose last;
} qf_none;

qf_status qf_none_init(qf_none *f, const qf_none_settings *settings);
void qf_none_reset(qf_none *f);
qf_status qf_none_step(qf_none *f, const qf_sample *in, qf_pose *out);
/* No family keys; returns QF_ERR_PARAM for any key. */
qf_status qf_none_set(qf_none_settings *s, const char *key, const char *value);

#ifdef __cplusplus
}
#endif
#endif
