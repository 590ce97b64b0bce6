/* SPDX-License-Identifier: MIT */
/* sizeof of the instance structs as symbol sizes (arm-none-eabi-nm -S), for
 * docs/firmware.md's capacity costs; tests/firmware_guide.sh --sizes. */
#include "qfilter/qfilter.h"
#include "qfilter/fx_chain.h"
#define S(T) char sz_##T[sizeof(T)];
S(qf_chain)
S(qf_config) S(qf_fx_chain) S(qf_spfir) S(qf_epfir) S(qf_adaptive) S(qf_predict) S(qf_fx_spfir)
    S(qf_fx_epfir) S(qf_fx_predict) S(qf_kalman) S(qf_des) S(qf_oneeuro) S(qf_none) S(qf_fx_kalman)
        S(qf_fx_des) S(qf_fx_oneeuro)
