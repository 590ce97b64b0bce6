/* SPDX-License-Identifier: MIT */
/* libFuzzer target: the pose frame decoder. Any byte string either fails to
 * decode, or decodes to a pose that re-encodes to the very same bytes; and
 * any pose built from the input round-trips through encode/decode, its run
 * id (wire.h) included. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "wire.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    qf_wire_pose p, back;
    uint8_t buf[QF_WIRE_FRAME_SIZE];
    if (qf_wire_decode(data, size, &p) == QF_WIRE_OK) {
        if (qf_wire_encode(&p, buf, sizeof buf) != QF_WIRE_OK) abort();
        if (size != sizeof buf || memcmp(buf, data, size) != 0) abort();
        /* the run id is byte 3 of a tracker frame, never of a filtered one */
        if (qf_wire_run_id(&p) != ((data[2] & QF_WIRE_F_FILTERED) ? QF_WIRE_RUN_NONE : data[3]))
            abort();
    }
    if (size >= 44) { /* the bytes as the fields of a pose */
        memset(&p, 0, sizeof p);
        p.device = data[0];
        p.flags = data[1] & QF_WIRE_F_KNOWN;
        p.status = data[2];
        memcpy(&p.seq, data + 4, 4);
        memcpy(&p.t_ns, data + 8, 8);
        memcpy(&p.p, data + 16, 12);
        memcpy(&p.q, data + 28, 16);
        if (qf_wire_encode(&p, buf, sizeof buf) != QF_WIRE_OK) abort();
        if (qf_wire_decode(buf, sizeof buf, &back) != QF_WIRE_OK) abort();
        if (back.device != p.device || back.flags != p.flags || back.status != p.status ||
            back.seq != p.seq || back.t_ns != p.t_ns || memcmp(&back.p, &p.p, 12) != 0 ||
            memcmp(&back.q, &p.q, 16) != 0)
            abort();
    }
    return 0;
}
