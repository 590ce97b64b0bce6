/* SPDX-License-Identifier: MIT */
#include "parse.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

int qfp_eq(const char *a, const char *b) { return a && b && strcmp(a, b) == 0; }

int qfp_choice(const char *value, const char *const *names, int count)
{
    for (int k = 0; k < count; k++)
        if (qfp_eq(value, names[k])) return k;
    return -1;
}

qf_status qfp_float(const char *s, float *out)
{
    if (!s || !out) return QF_ERR_NULL;
    char *end = NULL;
    errno = 0;
    float v = strtof(s, &end);
    if (end == s || *end != '\0' || !isfinite(v)) return QF_ERR_PARAM;
    *out = v;
    return QF_OK;
}

qf_status qfp_int(const char *s, int *out)
{
    if (!s || !out) return QF_ERR_NULL;
    char *end = NULL;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (end == s || *end != '\0' || errno != 0 || v < INT_MIN || v > INT_MAX) return QF_ERR_PARAM;
    *out = (int)v;
    return QF_OK;
}

qf_status qfp_float_list(const char *s, float *out, int cap, int *n)
{
    if (!s || !out || !n) return QF_ERR_NULL;
    int k = 0;
    const char *p = s;
    for (;;) {
        if (k >= cap) return QF_ERR_PARAM;
        char *end = NULL;
        float v = strtof(p, &end);
        if (end == p || !isfinite(v)) return QF_ERR_PARAM;
        out[k++] = v;
        if (*end == '\0') break;
        if (*end != ',') return QF_ERR_PARAM;
        p = end + 1;
    }
    *n = k;
    return QF_OK;
}
