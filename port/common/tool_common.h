/* SPDX-License-Identifier: MIT */
/*
 * What every command-line tool shares (qf-replay, qf-bridge; the Python tools
 * follow the same rules in host_tools/qfilter/options.py):
 *
 *  - the settings syntax: "--name VALUE", "--name=VALUE" and the bare word
 *    "name=VALUE" are one option, '-' and '_' in a name are the same;
 *  - the default device of a multi-device capture: the first device that
 *    moves (qft_motion: one of its valid orientations among the first
 *    QFT_MOVE_WINDOW records is more than QFT_MOVE_DEG from its first valid
 *    one), device 0 when none does;
 *  - the version printed by --version;
 *  - the names of the settings keys, for error messages.
 *
 * Header only (static inline), so each tool's link line is unchanged. Host
 * tool code, not part of the library.
 */
#ifndef QFILTER_TOOL_COMMON_H
#define QFILTER_TOOL_COMMON_H

#include <math.h>
#include <string.h>

#include "capture.h"

#define QFT_VERSION     "0.1.0" /* the Makefile's VERSION, qfilter.__version__ */
#define QFT_MOVE_WINDOW 512
#define QFT_MOVE_DEG    5.0
#define QFT_CHAIN_KEYS  "predict, trace, trace_weights, unit_tolerance, max_jump, max_gap_ms"
#define QFT_FAMILIES    "none, spfir, epfir, des, kalman, oneeuro, adaptive"

/* Length of NAME if arg is a settings word NAME=VALUE (NAME: a letter, then
 * letters, digits, '_' or '-'), else 0. "./a=b.pss" is not one. */
static inline size_t qft_setting_word(const char *arg)
{
    const char *p = arg;
    if (!((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z'))) return 0;
    while ((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') ||
           *p == '_' || *p == '-')
        p++;
    return *p == '=' ? (size_t)(p - arg) : 0;
}

/* Copies name (n bytes) to out (cap bytes) with '-' as '_'; 0, or -1 if too long. */
static inline int qft_canon(const char *name, size_t n, char *out, size_t cap)
{
    if (n >= cap) return -1;
    for (size_t i = 0; i < n; i++)
        out[i] = name[i] == '-' ? '_' : name[i];
    out[n] = '\0';
    return 0;
}

/* The keys of a family (src/<family>.c's _set), "" for none, NULL if unknown. */
static inline const char *qft_family_keys(const char *family)
{
    static const char *const table[][2] = {
        {"none", ""},
        {"spfir", "kernel, future, binomial, asymmetric"},
        {"epfir", "kernel, future, binomial, asymmetric"},
        {"des", "alpha, tau, interp"},
        {"kalman", "model, process, measure, tau"},
        {"oneeuro", "min_cutoff, beta, d_cutoff, beta_position"},
        {"adaptive", "knots, weights0, weights1, weights2, weights3, speed_lag, slow, fast, "
                     "slow_ramp, fast_ramp, slow_binomial, fast_binomial, ahead, slow_ahead, "
                     "fast_ahead, speed_lo, speed_hi, speed_window, form"},
    };
    for (size_t i = 0; i < sizeof table / sizeof table[0]; i++)
        if (strcmp(family, table[i][0]) == 0) return table[i][1];
    return NULL;
}

/* Whether key is one of family's keys or a chain key. */
static inline int qft_is_key(const char *family, const char *key)
{
    const char *lists[2] = {qft_family_keys(family), QFT_CHAIN_KEYS};
    size_t n = strlen(key);
    for (int l = 0; l < 2; l++) {
        const char *p = lists[l] ? lists[l] : "";
        while (*p) {
            size_t w = strcspn(p, ",");
            if (w == n && strncmp(p, key, n) == 0) return 1;
            p += w;
            while (*p == ',' || *p == ' ')
                p++;
        }
    }
    return 0;
}

/* The default-device rule over the first QFT_MOVE_WINDOW records. */
typedef struct {
    long records;
    unsigned have, moved; /* bit d: device d has a first valid pose / has moved */
    double first[QFC_MAX_DEVICES][4];
} qft_motion;

static inline void qft_motion_add(qft_motion *m, const qfc_record *rec)
{
    if (m->records >= QFT_MOVE_WINDOW) return;
    m->records++;
    const double cos_lim = cos(QFT_MOVE_DEG * 3.14159265358979323846 / 360.0);
    for (int d = 0; d < rec->ndev && d < QFC_MAX_DEVICES; d++) {
        const qf_quat q = rec->dev[d].q;
        double v[4] = {q.w, q.x, q.y, q.z};
        double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
        if (!isfinite(n) || !(n > 1e-6)) continue;
        for (int k = 0; k < 4; k++)
            v[k] /= n;
        if (!(m->have & (1u << d))) {
            memcpy(m->first[d], v, sizeof v);
            m->have |= 1u << d;
            continue;
        }
        double dot = 0.0;
        for (int k = 0; k < 4; k++)
            dot += v[k] * m->first[d][k];
        if (fabs(dot) < cos_lim) m->moved |= 1u << d;
    }
}

/* The first device that moved, else 0. */
static inline int qft_motion_device(const qft_motion *m)
{
    for (int d = 0; d < QFC_MAX_DEVICES; d++)
        if (m->moved & (1u << d)) return d;
    return 0;
}

#endif
