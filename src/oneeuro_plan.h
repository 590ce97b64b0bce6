/* SPDX-License-Identifier: MIT */
/*
 * Internal: the 1€ filter's settings rules, one copy for the float filter
 * (oneeuro.c) and the fixed-point one (fx_oneeuro.c).
 */
#ifndef QFILTER_ONEEURO_PLAN_H
#define QFILTER_ONEEURO_PLAN_H

#include "qfilter/oneeuro.h"

/* Largest accepted cutoff: finite and far beyond any sample rate. */
#define QFI_MAX_CUTOFF_HZ 1.0e30f

static inline int qfi_oneeuro_cutoff_ok(float hz) { return hz > 0.0f && hz <= QFI_MAX_CUTOFF_HZ; }
static inline int qfi_oneeuro_beta_ok(float b) { return b >= 0.0f && b <= 3.0e38f; }

static inline int qfi_oneeuro_settings_valid(const qf_oneeuro_settings *s)
{
    return qfi_oneeuro_cutoff_ok(s->min_cutoff_hz) && qfi_oneeuro_cutoff_ok(s->d_cutoff_hz) &&
           qfi_oneeuro_beta_ok(s->beta) && qfi_oneeuro_beta_ok(s->beta_position);
}

#endif
