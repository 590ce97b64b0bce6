/* SPDX-License-Identifier: MIT */
/*
 * The fixed-point FIR families' shared state (fx_spfir, fx_epfir): the
 * window's bookkeeping of qfilter/fir.h in fixed point, and the kernel a in
 * Q1.30 that the position half of both uses (src/fx_fir_scaffold.h).
 */
#ifndef QFILTER_FX_FIR_H
#define QFILTER_FX_FIR_H

#include "qfilter/fir.h"
#include "qfilter/fx_guard.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct qf_fx_fir_state {
    qf_fx_guard guard;
    int past, future, n, head, count, position_started; /* as qf_fir_state */
    int taps16; /* every a has zero low 16 bits: exact 2-MULS position sums */
    qf_fx_pose last;
} qf_fx_fir_state;

#ifdef __cplusplus
}
#endif
#endif
