/* SPDX-License-Identifier: MIT */
/*
 * A filter chain selected by name: guard -> smoother (one family from
 * qfilter/families.def) -> optional velocity-extrapolation predictor. The
 * replay tool, the bridge, the firmware and the Python binding all build
 * their filters through this one API, so the same settings give the same
 * output everywhere.
 *
 * Settings as text: qf_config_parse() takes "FAMILY key=value ..." (or
 * "key=value" lines), e.g.
 *     spfir kernel=1,4,6,4,1 future=2 predict=2 trace=5 trace_weights=binomial
 *     des alpha=0.3 tau=1 interp=slerp
 *     kalman model=cv process=0.001 measure=0.1
 *     oneeuro min_cutoff=1 beta=0.5 d_cutoff=1
 * Chain keys (any family): predict=TAU (enables the predictor), trace=N,
 * trace_weights=binomial|uniform, unit_tolerance=X, max_jump=RAD,
 * max_gap_ms=MS. Family keys are documented in each family's header.
 * Lines starting with '#' are comments.
 */
#ifndef QFILTER_CHAIN_H
#define QFILTER_CHAIN_H

#include <stddef.h>

#include "qfilter/version.h"
/* one include per family of families.def */
#include "qfilter/none.h"
#include "qfilter/des.h"
#include "qfilter/epfir.h"
#include "qfilter/kalman.h"
#include "qfilter/oneeuro.h"
#include "qfilter/spfir.h"
#include "qfilter/adaptive.h"
#include "qfilter/predict.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum qf_family {
#define QF_FAMILY(name, NAME) QF_FILTER_##NAME,
#include "qfilter/families.def"
#undef QF_FAMILY
    QF_FILTER_COUNT
} qf_family;

typedef struct qf_config {
    qf_family family;
    union {
#define QF_FAMILY(name, NAME) qf_##name##_settings name;
#include "qfilter/families.def"
#undef QF_FAMILY
    } s;
    qf_guard_settings guard; /* copied into the family's settings at init */
    int predict;             /* 1: run the predictor after the smoother */
    qf_predict_settings predictor;
} qf_config;

typedef struct qf_chain {
    qf_config config;
    union {
#define QF_FAMILY(name, NAME) qf_##name name;
#include "qfilter/families.def"
#undef QF_FAMILY
    } f;
    qf_predict predictor;
} qf_chain;

/* Name of a family ("spfir"), NULL if out of range. */
const char *qf_family_name(qf_family family);
/* Family by name; QF_ERR_PARAM if unknown. */
qf_status qf_family_from_name(const char *name, qf_family *family);

/* Defaults of a family (its qf_<name>_defaults, guard defaults, no predictor). */
qf_status qf_config_defaults(qf_config *c, qf_family family);
/* Set one key. Family keys go to the current family. */
qf_status qf_config_set(qf_config *c, const char *key, const char *value);
/* Parse settings text (see above) on top of *c. A leading family name
 * selects that family's defaults first. On error *c is unchanged and, if
 * err_pos is not NULL, *err_pos is the offset of the offending token. */
qf_status qf_config_parse(qf_config *c, const char *text, size_t *err_pos);
qf_status qf_chain_init(qf_chain *ch, const qf_config *c);

/* ABI-checked forms (qfilter/version.h). In C and C++ the five calls above
 * are macros over these, passing what the caller was compiled with; on a
 * mismatch they return QF_ERR_ABI and touch nothing (qf_chain_init_abi
 * only marks the chain unusable: its first int, so that a later
 * qf_chain_step returns QF_ERR_PARAM). The plain functions stay exported
 * for bindings that allocate by qf_chain_sizeof() and qf_config_sizeof(). */
qf_status qf_config_defaults_abi(qf_config *c, qf_family family, int abi_version, int max_taps,
                                 int max_trace, size_t config_size);
qf_status qf_config_set_abi(qf_config *c, const char *key, const char *value, int abi_version,
                            int max_taps, int max_trace, size_t config_size);
qf_status qf_config_parse_abi(qf_config *c, const char *text, size_t *err_pos, int abi_version,
                              int max_taps, int max_trace, size_t config_size);
qf_status qf_chain_init_abi(qf_chain *ch, const qf_config *c, int abi_version, int max_taps,
                            int max_trace, size_t chain_size, size_t config_size);
#define QF_ABI_ARGS_ QF_ABI_VERSION, QF_MAX_TAPS, QF_MAX_TRACE
#define qf_config_defaults(c, family)                                                              \
    qf_config_defaults_abi((c), (family), QF_ABI_ARGS_, sizeof(qf_config))
#define qf_config_set(c, key, value)                                                               \
    qf_config_set_abi((c), (key), (value), QF_ABI_ARGS_, sizeof(qf_config))
#define qf_config_parse(c, text, err_pos)                                                          \
    qf_config_parse_abi((c), (text), (err_pos), QF_ABI_ARGS_, sizeof(qf_config))
#define qf_chain_init(ch, c)                                                                       \
    qf_chain_init_abi((ch), (c), QF_ABI_ARGS_, sizeof(qf_chain), sizeof(qf_config))

void qf_chain_reset(qf_chain *ch);
qf_status qf_chain_step(qf_chain *ch, const qf_sample *in, qf_pose *out);
/* Run without commit: the current output extrapolated by tau samples
 * (needs the predictor: QF_ERR_PARAM without one). State untouched. */
qf_status qf_chain_peek(const qf_chain *ch, float tau, qf_pose *out);
/* qf_chain_step over n samples in one call (bindings, batch work): out[i]
 * and status[i] per sample (src/chain_batch.c). Stops at the first error
 * status (QF_ERR_*) and returns it, else QF_OK; n == 0 does nothing. */
qf_status qf_chain_run(qf_chain *ch, const qf_sample *in, size_t n, qf_pose *out,
                       qf_status *status);
/* The same over the arrays a binding holds (numpy's float64, row-major), so
 * that it pays no per-sample conversion of its own: t_ns[n], q[4n] (w x y z),
 * p[3n] or NULL (no position), flags[n] or NULL (QF_SAMPLE_POSITION when p is
 * given, else 0); outputs q_out[4n], p_out[3n] (may be NULL when p is) and
 * status[n]. Inputs are rounded to float as a C cast does (beyond float's
 * range: an infinity), so the outputs are qf_chain_run's on the same values. */
qf_status qf_chain_run_f64(qf_chain *ch, size_t n, const int64_t *t_ns, const double *q,
                           const double *p, const uint32_t *flags, double *q_out, double *p_out,
                           qf_status *status);
/* sizeof(qf_chain) and sizeof(qf_config), for bindings that allocate instances. */
size_t qf_chain_sizeof(void);
size_t qf_config_sizeof(void);

#ifdef __cplusplus
}
#endif
#endif
