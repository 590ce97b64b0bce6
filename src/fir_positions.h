/* SPDX-License-Identifier: MIT */
/*
 * Internal: the position half shared by the two FIR families (spfir, epfir).
 * Positions are linear, so they go through the kernel a directly (no offset
 * mask), over a ring of 2n lane4 entries in which every entry is written
 * twice so the window [h+1, h+n] is contiguous. Until the first position of
 * a (re)started segment arrives the ring holds no real data; it is then
 * filled with that position (the object held still before, like the
 * orientation's virtual history).
 */
#ifndef QFILTER_FIR_POSITIONS_H
#define QFILTER_FIR_POSITIONS_H

#include "lane4.h"

/* The virtual history: p held still over the 2n ring entries in use. */
static inline void qfi_fir_positions_fill(qf_lane4 *ring, int n, qf_vec3 p)
{
    for (int k = 0; k < 2 * n; k++)
        ring[k] = qfi_lane4_vec3(p);
}

/* Append p at slot h (the ring head after this step) and return the kernel
 * sum over the window; *started records whether the ring holds real data. */
static inline qf_lane4 qfi_fir_positions_step(qf_lane4 *ring, const qf_lane4 *a4, int n, int h,
                                              int *started, qf_vec3 p)
{
    if (!*started) {
        qfi_fir_positions_fill(ring, n, p);
        *started = 1;
    }
    ring[h] = ring[h + n] = qfi_lane4_vec3(p);
    return qfi_lane4_weighted_sum_vec(a4, &ring[h + 1], n);
}

#endif
