/* SPDX-License-Identifier: MIT */
/*
 * The fixed-point chain: guard -> smoother -> optional predictor, like
 * qf_chain (qfilter/chain.h) and selected by the same settings text: parse
 * with qf_config_parse() and pass the qf_config here; init converts the
 * settings to the fixed-point formats once. Families: those of
 * qfilter/fx_families.def (fx_oneeuro's adaptive cutoff by a per-sample
 * reciprocal with exponent tracking, qfilter/fx_oneeuro.h; fx_adaptive has
 * the incremental form only: form=direct is QF_ERR_PARAM).
 */
#ifndef QFILTER_FX_CHAIN_H
#define QFILTER_FX_CHAIN_H

#include <stddef.h>

#include "qfilter/chain.h"
/* one include per family of fx_families.def (tests/check_registry.sh) */
#include "qfilter/fx_adaptive.h"
#include "qfilter/fx_des.h"
#include "qfilter/fx_epfir.h"
#include "qfilter/fx_kalman.h"
#include "qfilter/fx_none.h"
#include "qfilter/fx_oneeuro.h"
#include "qfilter/fx_predict.h"
#include "qfilter/fx_spfir.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct qf_fx_chain {
    qf_family family;
    int predict;
    union {
#define QF_FX_FAMILY(name, NAME, state) qf_fx_##name name;
#include "qfilter/fx_families.def"
#undef QF_FX_FAMILY
    } f;
    qf_fx_predict predictor;
} qf_fx_chain;

/* 1 if the family has a fixed-point build. */
int qf_fx_family_supported(qf_family family);
/* Settings of c (guard settings copied into the family's, as qf_chain_init
 * does). QF_ERR_PARAM for a family without fixed-point build or settings
 * outside the fixed-point bounds (see each fx_<family>.h). */
qf_status qf_fx_chain_init(qf_fx_chain *ch, const qf_config *c);
/* ABI-checked form (qfilter/version.h): qf_fx_chain_init() is a macro over
 * it passing the caller's build values; QF_ERR_ABI on a mismatch, with the
 * chain marked unusable (family and predict, its first two ints). */
qf_status qf_fx_chain_init_abi(qf_fx_chain *ch, const qf_config *c, int abi_version, int max_taps,
                               int max_trace, size_t chain_size, size_t config_size);
#define qf_fx_chain_init(ch, c)                                                                    \
    qf_fx_chain_init_abi((ch), (c), QF_ABI_ARGS_, sizeof(qf_fx_chain), sizeof(qf_config))
void qf_fx_chain_reset(qf_fx_chain *ch);
qf_status qf_fx_chain_step(qf_fx_chain *ch, const qf_fx_sample *in, qf_fx_pose *out);
/* Float in, float out (hosts, tests, bindings): converts the sample with
 * qf_fx_sample_from_float and the output with qf_fx_pose_to_float. A sample
 * without fixed-point form gets the float guard's status (in the float
 * guard's order of tests) and repeats the previous output. */
qf_status qf_fx_chain_step_float(qf_fx_chain *ch, const qf_sample *in, qf_pose *out);
/* qf_fx_chain_step_float over n samples (bindings): status[i] and out[i]
 * per sample; stops at the first error status and returns it, else QF_OK. */
qf_status qf_fx_chain_run_float(qf_fx_chain *ch, const qf_sample *in, size_t n, qf_pose *out,
                                int32_t *status);
/* The last output (what a rejection repeats). */
qf_status qf_fx_chain_last(const qf_fx_chain *ch, qf_fx_pose *out);
size_t qf_fx_chain_sizeof(void);

#ifdef __cplusplus
}
#endif
#endif
