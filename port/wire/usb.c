/* SPDX-License-Identifier: MIT */
/* USB receive queue and ZLP avoidance (usb.h). */
#include "usb.h"

#include <string.h>

void qf_usb_rx_init(qf_usb_rx *rx)
{
    memset(rx, 0, sizeof *rx);
    qf_wire_stream_init(&rx->stream);
}

void qf_usb_rx_restart(qf_usb_rx *rx)
{
    qf_usb_rx_stats keep = rx->stats;
    qf_wire_stream_stats keep_stream = rx->stream.stats;
    qf_usb_rx_init(rx);
    rx->stats = keep;
    rx->stream.stats = keep_stream;
}

size_t qf_usb_rx_transfer(qf_usb_rx *rx, const uint8_t *data, size_t n)
{
    rx->stats.transfers++;
    if (n == 0) { /* a ZLP ends a transfer: nothing to decode, not an end of stream */
        rx->stats.zlps++;
        return 0;
    }
    if (!data) return 0;
    if (rx->pos > 0) { /* compact: the decoded bytes are no longer needed */
        memmove(rx->buf, rx->buf + rx->pos, rx->len - rx->pos);
        rx->len -= rx->pos;
        rx->pos = 0;
    }
    size_t room = sizeof rx->buf - rx->len, keep = n < room ? n : room;
    memcpy(rx->buf + rx->len, data, keep);
    rx->len += keep;
    rx->stats.bytes += keep;
    rx->stats.overruns += n - keep;
    return keep;
}

int qf_usb_rx_next(qf_usb_rx *rx, qf_wire_pose *pose)
{
    while (rx->pos < rx->len) {
        size_t used = 0;
        int got =
            qf_wire_stream_feed(&rx->stream, rx->buf + rx->pos, rx->len - rx->pos, &used, pose);
        rx->pos += used;
        if (got) return 1;
    }
    rx->pos = rx->len = 0;
    return 0;
}

size_t qf_usb_tx_length(size_t n, size_t max_packet)
{
    if (max_packet < 2u || n % max_packet != 0) return n;
    return n + 1u;
}
