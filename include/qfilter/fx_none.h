/* SPDX-License-Identifier: MIT */
/* Fixed-point identity filter: the fx guard alone (qfilter/none.h). */
#ifndef QFILTER_FX_NONE_H
#define QFILTER_FX_NONE_H

#include "qfilter/fx_guard.h"
#include "qfilter/none.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef qf_none_settings qf_fx_none_settings;
extern const qf_fx_none_settings qf_fx_none_defaults;

typedef struct qf_fx_none {
    qf_fx_guard guard;
    qf_fx_pose last;
} qf_fx_none;

qf_status qf_fx_none_init(qf_fx_none *f, const qf_fx_none_settings *settings);
void qf_fx_none_reset(qf_fx_none *f);
qf_status qf_fx_none_step(qf_fx_none *f, const qf_fx_sample *in, qf_fx_pose *out);
/* The float family's keys (none). */
qf_status qf_fx_none_set(qf_fx_none_settings *s, const char *key, const char *value);

#ifdef __cplusplus
}
#endif
#endif
