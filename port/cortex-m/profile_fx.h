/* SPDX-License-Identifier: MIT */
/*
 * The fixed-point rows of the profiling firmware (filters named *_fx in
 * filters.c): the same settings text through qf_fx_chain. The input is
 * converted to fixed point before the timed call (a fixed-point device
 * receives integer wire data, so conversion is not part of a step) and the
 * output back to float after it, for the parity check against the host.
 */
#ifndef QFP_PROFILE_FX_H
#define QFP_PROFILE_FX_H

#include <stddef.h>

#include "counter.h"
#include "profile_data.h"
#include "qfilter/fx_chain.h"

/* units of a step that was not timed (its float sample has no fixed-point
 * form: non-finite values; the host computes it the same way) */
#define QFP_UNTIMED 0xFFFFFFFFu

/* One step of input i through ch; *units the instructions of the timed
 * qf_fx_chain_step, or QFP_UNTIMED. */
qf_status qfp_fx_step(qf_fx_chain *ch, const qfp_counter *counter, unsigned i, qf_pose *out,
                      uint32_t *units);
/* Bytes of one fixed-point instance (family + predictor when used). */
size_t qfp_fx_ram(const qf_config *cfg);

#endif
