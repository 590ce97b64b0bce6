/* SPDX-License-Identifier: MIT */
/* Internal: strict parsers for settings values (whole string must parse,
 * finite, no locale surprises beyond strtof's). */
#ifndef QFILTER_PARSE_H
#define QFILTER_PARSE_H

#include "qfilter/types.h"

qf_status qfp_float(const char *s, float *out);
qf_status qfp_int(const char *s, int *out);
/* Comma-separated floats, 1..cap of them. */
qf_status qfp_float_list(const char *s, float *out, int cap, int *n);
/* 1 if a equals b. */
int qfp_eq(const char *a, const char *b);
/* The position of value among names[0..count-1] (an enum's value names in
 * its order), -1 if it is none of them. */
int qfp_choice(const char *value, const char *const *names, int count);

#endif
