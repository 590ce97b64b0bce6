/* SPDX-License-Identifier: MIT */
/* libFuzzer target: the CAN reassembler. The input is a script mixing the
 * genuine fragments of two poses (any order, drops, repeats) with arbitrary
 * frames. Every emitted pose must be exactly one of the genuine ones, or (if
 * the fuzzer forged a CRC) at least a frame that re-encodes consistently; a
 * pose is never emitted half-assembled. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "can.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int same(const qf_wire_pose *a, const qf_wire_pose *b)
{
    return a->device == b->device && a->flags == b->flags && a->status == b->status &&
           a->seq == b->seq && a->t_ns == b->t_ns && memcmp(&a->p, &b->p, 12) == 0 &&
           memcmp(&a->q, &b->q, 16) == 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    qf_wire_pose genuine[2];
    qf_can_frame frag[2][QF_CAN_FRAGMENTS], fd[2];
    memset(genuine, 0, sizeof genuine);
    for (int g = 0; g < 2; g++) {
        genuine[g].device = (uint8_t)(g + 1);
        genuine[g].flags = QF_WIRE_F_VALID;
        genuine[g].seq = size > (size_t)g ? data[g] : 0u;
        genuine[g].t_ns = 1000 + g;
        genuine[g].q.w = 1.0f;
        if (qf_can_fragment(&genuine[g], QF_CAN_DEFAULT_BASE, frag[g], QF_CAN_FRAGMENTS) != 6)
            abort();
        if (qf_can_encode_fd(&genuine[g], QF_CAN_DEFAULT_BASE, &fd[g]) != QF_WIRE_OK) abort();
    }
    qf_can_reasm r;
    qf_can_reasm_init(&r, QF_CAN_DEFAULT_BASE);
    uint64_t pushed = 0;
    for (size_t i = 2; i < size;) {
        uint8_t op = data[i++];
        qf_can_frame f;
        if (op < 12) {
            f = frag[op / 6][op % 6];
        } else if (op < 14) {
            f = fd[op - 12];
        } else { /* an arbitrary frame: id (4), fd/len (1), payload */
            memset(&f, 0, sizeof f);
            if (i + 5 > size) break;
            memcpy(&f.id, data + i, 4);
            f.fd = data[i + 4] & 1u;
            f.len = (uint8_t)((data[i + 4] >> 1) % 65);
            i += 5;
            size_t take = size - i < f.len ? size - i : f.len;
            memcpy(f.data, data + i, take);
            i += take;
        }
        qf_wire_pose p;
        pushed++;
        if (qf_can_reasm_push(&r, &f, &p)) {
            if (p.device == 1 || p.device == 2) {
                if (p.seq == genuine[p.device - 1].seq && !same(&p, &genuine[p.device - 1]))
                    abort();
            }
            uint8_t buf[QF_WIRE_FRAME_SIZE];
            qf_wire_pose back;
            if (qf_wire_encode(&p, buf, sizeof buf) != QF_WIRE_OK) abort();
            if (qf_wire_decode(buf, sizeof buf, &back) != QF_WIRE_OK || !same(&p, &back)) abort();
        }
    }
    const qf_can_stats *st = &r.stats;
    if (st->frames != pushed) abort();
    if (st->poses + st->crc_errors + st->mismatches > st->frames) abort();
    return 0;
}
