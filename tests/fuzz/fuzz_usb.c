/* SPDX-License-Identifier: MIT */
/* libFuzzer target: the USB receive path (port/wire/usb.h), bulk IN
 * transfers -> queue -> COBS stream decoder -> poses. The first input byte
 * picks the mode. Clean (even): the genuine byte stream of three poses is cut
 * into transfers whose lengths come from the input, zero-length ones (ZLPs)
 * included; exactly the three poses must come out, in order, whatever the
 * cut. Dirty (odd): arbitrary bytes as transfers of arbitrary lengths, fed
 * and decoded in interleaved steps; every pose that comes out must
 * re-encode to itself, and the byte and frame counters must add up. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "usb.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int same(const qf_wire_pose *a, const qf_wire_pose *b)
{
    return a->device == b->device && a->flags == b->flags && a->status == b->status &&
           a->seq == b->seq && a->t_ns == b->t_ns && memcmp(&a->p, &b->p, 12) == 0 &&
           memcmp(&a->q, &b->q, 16) == 0;
}

static qf_usb_rx rx; /* large: static */

static void clean(const uint8_t *data, size_t size)
{
    qf_wire_pose genuine[3];
    uint8_t stream[1 + 3 * QF_WIRE_SERIAL_MAX];
    size_t len = 1;
    stream[0] = 0;
    memset(genuine, 0, sizeof genuine);
    for (int g = 0; g < 3; g++) {
        genuine[g].device = (uint8_t)g;
        genuine[g].flags = QF_WIRE_F_VALID | QF_WIRE_F_POSITION;
        genuine[g].seq = 7u + (uint32_t)g;
        genuine[g].t_ns = (int64_t)g * 1000;
        genuine[g].q.w = 1.0f;
        genuine[g].p.x = size > (size_t)g ? (float)data[g] : 0.0f; /* zero bytes: COBS blocks */
        size_t n = qf_wire_encode_serial(&genuine[g], stream + len, sizeof stream - len);
        if (n == 0) abort();
        len += n;
    }
    qf_usb_rx_init(&rx);
    size_t pos = 0, zlps = 0, got = 0, i = 0;
    while (pos < len) {
        size_t n = i < size ? data[i++] % 80u : len - pos; /* after the input: the rest */
        if (n > len - pos) n = len - pos;
        if (n == 0) zlps++;
        if (qf_usb_rx_transfer(&rx, stream + pos, n) != n) abort();
        pos += n;
        qf_wire_pose p;
        while (qf_usb_rx_next(&rx, &p)) {
            if (got >= 3 || !same(&p, &genuine[got])) abort();
            got++;
        }
    }
    if (got != 3 || rx.stats.zlps != zlps || rx.stats.overruns != 0 || rx.stats.bytes != len)
        abort();
}

static void dirty(const uint8_t *data, size_t size)
{
    qf_usb_rx_init(&rx);
    uint64_t fed = 0, poses = 0;
    for (size_t i = 0; i + 2 <= size;) {
        size_t n = (size_t)data[i] | (size_t)(data[i + 1] & 0x3Fu) << 8; /* up to 16383 */
        int decode = (data[i + 1] & 0x40u) != 0;
        i += 2;
        size_t take = n < size - i ? n : size - i;
        qf_usb_rx_transfer(&rx, data + i, take);
        fed += take;
        i += take;
        qf_wire_pose p;
        while (decode && qf_usb_rx_next(&rx, &p)) {
            uint8_t buf[QF_WIRE_FRAME_SIZE];
            qf_wire_pose back;
            if (qf_wire_encode(&p, buf, sizeof buf) != QF_WIRE_OK) abort();
            if (qf_wire_decode(buf, sizeof buf, &back) != QF_WIRE_OK || !same(&p, &back)) abort();
            poses++;
        }
    }
    if (rx.stats.bytes + rx.stats.overruns != fed) abort();
    if (rx.stream.stats.frames != poses) abort();
    /* the device side never sends a transfer that needs a ZLP */
    for (size_t n = 1; n < 2048; n++) {
        size_t send = qf_usb_tx_length(n, QF_USB_FS_PACKET);
        if (send % QF_USB_FS_PACKET == 0 || send % QF_USB_HS_PACKET == 0 || send < n ||
            send > n + 1)
            abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0) return 0;
    if (data[0] & 1u)
        dirty(data + 1, size - 1);
    else
        clean(data + 1, size - 1);
    return 0;
}
