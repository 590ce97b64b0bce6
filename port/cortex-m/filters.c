/* SPDX-License-Identifier: MIT */
#include <string.h>

#include "profile_data.h"

/* qf-tune's shape (the adaptive_fit rows below), in both forms */
#define QFP_ADAPTIVE_FIT                                                                           \
    "adaptive knots=0.2,0.6,1.5,4 "                                                                \
    "weights0=0.1125,0.105,0.0975,0.09,0.0825,0.075,0.0675,0.06,0.0525,0.045,0.0375,0.03,"         \
    "0.0225,0.015,0.0075 "                                                                         \
    "weights1=0.0875,0.08167,0.07583,0.07,0.06417,0.05833,0.0525,0.04667,0.04083,0.035,"           \
    "0.02917,0.02333,0.0175,0.01167,0.005833 "                                                     \
    "weights2=0.05,0.04667,0.04333,0.04,0.03667,0.03333,0.03,0.02667,0.02333,0.02,0.01667,"        \
    "0.01333,0.01,0.006667,0.003333 "                                                              \
    "weights3=0.01875,0.0175,0.01625,0.015,0.01375,0.0125,0.01125,0.01,0.00875,0.0075,"            \
    "0.00625,0.005,0.00375,0.0025,0.00125 "                                                        \
    "speed_window=4 speed_lag=1"

/* The filters the firmware profiles, built through the chain API. Families
 * not registered in include/qfilter/families.def fail qf_config_parse and
 * are skipped at run time, so the list can name families that land later.
 * `none` and `none_pred` (guard alone; guard + predictor) measure the shared
 * cost every other filter pays. */
const qfp_filter qfp_filters[] = {
    {"none", "none"},
    {"none_pred", "none predict=2 trace=5"},
    {"spfir5_pred", "spfir kernel=1,4,6,4,1 predict=2 trace=5"},
    {"epfir5", "epfir kernel=1,4,6,4,1"},
    {"des", "des alpha=0.3 tau=1"},
    {"kalman_cv", "kalman model=cv process=0.001 measure=0.1"},
    {"kalman_ca", "kalman model=ca process=0.001 measure=0.1"},
    {"oneeuro", "oneeuro min_cutoff=1 beta=0.5 d_cutoff=1"},
    /* the adaptive family's defaults (include/qfilter/adaptive.h) spelled
     * out, so that the row keeps measuring these settings whatever the
     * settings struct or its defaults become */
    {"adaptive16",
     "adaptive slow_ramp=16 fast_ramp=8 ahead=0 speed_lo=0.2 speed_hi=1.5 speed_window=6"},
    /* the shape qf-tune fits (4 knots x 15 offsets, speed lag 1, docs/tuning.md
     * section 5), with weights of realistic size: soft float's cost depends on
     * the operands (knot j: weights proportional to 16 - k, summing to 0.9,
     * 0.7, 0.4, 0.15: smoothing that fades with speed) */
    {"adaptive_fit", QFP_ADAPTIVE_FIT},
    /* the same in the incremental form, the one qf-tune writes
     * (include/qfilter/adaptive.h: one new displacement a step) */
    {"adaptive_fit_inc", QFP_ADAPTIVE_FIT " form=incremental"},
    /* the fixed-point build (qf_fx_chain, include/qfilter/fx_chain.h), same
     * settings */
    {"none_fx", "none"},
    {"spfir5_pred_fx", "spfir kernel=1,4,6,4,1 predict=2 trace=5"},
    {"epfir5_fx", "epfir kernel=1,4,6,4,1"},
    {"des_fx", "des alpha=0.3 tau=1"},
    {"kalman_cv_fx", "kalman model=cv process=0.001 measure=0.1"},
    {"kalman_ca_fx", "kalman model=ca process=0.001 measure=0.1"},
    {"oneeuro_fx", "oneeuro min_cutoff=1 beta=0.5 d_cutoff=1"},
    /* the adaptive filter's fixed-point build has the incremental form only
     * (include/qfilter/fx_adaptive.h) */
    {"adaptive_fit_fx", QFP_ADAPTIVE_FIT " form=incremental"},
};
const unsigned qfp_filter_count = sizeof qfp_filters / sizeof qfp_filters[0];

int qfp_filter_is_fx(unsigned f)
{
    const size_t n = strlen(qfp_filters[f].name);
    return n > 3 && !strcmp(qfp_filters[f].name + n - 3, "_fx");
}

static uint32_t fnv_word(uint32_t h, uint32_t word)
{
    for (int k = 0; k < 4; k++) {
        h ^= (word >> (8 * k)) & 0xFFu;
        h *= 16777619u;
    }
    return h;
}

static uint32_t float_bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

uint32_t qfp_checksum(uint32_t h, qf_status status, const qf_pose *out)
{
    const float v[7] = {out->q.w, out->q.x, out->q.y, out->q.z, out->p.x, out->p.y, out->p.z};
    h = fnv_word(h, (uint32_t)status);
    for (int k = 0; k < 7; k++)
        h = fnv_word(h, float_bits(v[k]));
    return h;
}

uint16_t qfp_step_tag(qf_status status, const qf_pose *out)
{
    const uint32_t h = qfp_checksum(QFP_CHECKSUM_INIT, status, out);
    const uint32_t fold = (h ^ (h >> 12) ^ (h >> 24)) & 0xFFFu;
    const unsigned st = (unsigned)status < 15u ? (unsigned)status : 15u;
    return (uint16_t)(fold << 4 | st);
}
