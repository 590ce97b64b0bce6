/* SPDX-License-Identifier: MIT */
/*
 * Internal: the 1€ filter's settings rules and defaults, one copy for the float filter
 * (oneeuro.c) and the fixed-point one (fx_oneeuro.c).
 */
#ifndef QFILTER_ONEEURO_PLAN_H
#define QFILTER_ONEEURO_PLAN_H

#include "qfilter/oneeuro.h"

/* Largest accepted cutoff: finite and far beyond any sample rate. */
#define QFI_MAX_CUTOFF_HZ 1.0e30f

/*
 * The defaults of qf_oneeuro_defaults and qf_fx_oneeuro_defaults
 * (min_cutoff, beta, d_cutoff, beta_position, guard). Casiez et al. tune
 * the 1€ filter in two steps: beta = 0 and min_cutoff as low as the jitter
 * at rest allows, then beta up until fast motion no longer lags. Measured on the 120 Hz OptiTrack
 * head recording (vr_head_trajectory/optitrack_head_vr_gameplay_example0.csv, first 50 s) with 0.5°
 * RMS rotation noise and 1 mm RMS position noise added, RMS error against the clean recording (raw:
 * 0.50°, 0.99 mm): min_cutoff 1 Hz:  beta 0.3 -> 1.82°, 3 -> 0.69°, 10 -> 0.41°, 30 -> 0.32°, 100
 * -> 0.34°   (min_cutoff 0.5–2 Hz changes this by < 0.01° at beta 30) beta_position:    250 -> 0.81
 * mm, 500 -> 0.79 mm, 1000 -> 0.82 mm Small betas (0.1–1, the values often quoted for other units)
 * lag head turns so much that the output is worse than the raw stream. Head motion has a median
 * speed of 0.2 rad/s, so beta 30 s/rad puts the cutoff near 7 Hz in ordinary motion and at 1 Hz at
 * rest. d_cutoff 1 Hz is the value of the reference implementation. tests/py/test_oneeuro_oracle.py
 * re-checks that the defaults beat the raw stream and their neighbours.
 */
#define QFI_ONEEURO_DEFAULTS 1.0f, 30.0f, 1.0f, 500.0f, QF_GUARD_DEFAULTS_INIT

static inline int qfi_oneeuro_cutoff_ok(float hz) { return hz > 0.0f && hz <= QFI_MAX_CUTOFF_HZ; }
static inline int qfi_oneeuro_beta_ok(float b) { return b >= 0.0f && b <= 3.0e38f; }

static inline int qfi_oneeuro_settings_valid(const qf_oneeuro_settings *s)
{
    return qfi_oneeuro_cutoff_ok(s->min_cutoff_hz) && qfi_oneeuro_cutoff_ok(s->d_cutoff_hz) &&
           qfi_oneeuro_beta_ok(s->beta) && qfi_oneeuro_beta_ok(s->beta_position);
}

#endif
