/* SPDX-License-Identifier: MIT */
/*
 * The CSV form of filter outputs, shared by qf-replay and qf-bridge so both
 * print byte-identical rows:
 *     t,qw,qx,qy,qz,status[,px,py,pz]
 * t is the int64 ns time printed exactly as seconds with 9 decimals;
 * components are %.9g (a float32 round-trips); status is qf_status_str().
 * Host tool code (stdio), not part of the library.
 */
#ifndef QFILTER_POSE_CSV_H
#define QFILTER_POSE_CSV_H

#include <stdint.h>
#include <stdio.h>

#include "qfilter/types.h"

/* The header line, with the position columns if has_p. */
void qfo_csv_header(FILE *f, int has_p);
/* One output row. */
void qfo_csv_row(FILE *f, int64_t t_ns, const qf_pose *out, qf_status status, int has_p);

#endif
