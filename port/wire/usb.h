/* SPDX-License-Identifier: MIT */
/*
 * USB mapping of the pose frame (docs/wire-format.md, "USB"): pure functions
 * on bytes, the libusb link and the FunctionFS device side live in
 * port/posix/.
 *
 * Both bulk endpoints carry the serial COBS stream (0x00-delimited frames),
 * so a transfer boundary need not be a frame boundary. Receive path: each
 * completed bulk IN transfer is queued whole (qf_usb_rx_transfer), then
 * poses are taken out through the stream decoder (qf_usb_rx_next). A
 * zero-length transfer (a ZLP) is an empty read, counted, never the end of
 * the stream. Send path: a transfer that is an exact multiple of
 * wMaxPacketSize would need a ZLP to complete at the receiver;
 * qf_usb_tx_length() says how long to make it instead (one more 0x00, an
 * empty frame the decoder treats as idle fill).
 */
#ifndef QF_WIRE_USB_H
#define QF_WIRE_USB_H

#include "wire.h"

#ifdef __cplusplus
extern "C" {
#endif

#define QF_USB_CLASS_VENDOR 0xFFu
#define QF_USB_EP_IN        0x81u /* bulk IN: device -> host, tracker frames */
#define QF_USB_EP_OUT       0x02u /* bulk OUT: host -> device, filtered frames */
#define QF_USB_FS_PACKET    64u   /* wMaxPacketSize, full speed */
#define QF_USB_HS_PACKET    512u  /* wMaxPacketSize, high speed */
#ifndef QF_USB_RX_BUF
#define QF_USB_RX_BUF 16384u /* queued transfer bytes not yet decoded */
#endif

typedef struct qf_usb_rx_stats {
    uint64_t transfers; /* transfers queued (ZLPs included) */
    uint64_t zlps;      /* zero-length transfers */
    uint64_t bytes;     /* bytes queued */
    uint64_t overruns;  /* bytes dropped: the queue was full */
} qf_usb_rx_stats;

typedef struct qf_usb_rx {
    uint8_t buf[QF_USB_RX_BUF];
    size_t len, pos; /* undecoded bytes buf[pos..len) */
    qf_wire_stream stream;
    qf_usb_rx_stats stats;
} qf_usb_rx;

void qf_usb_rx_init(qf_usb_rx *rx);
/* The device went away and came back: the partial frame is dropped (the
 * next delimiter would resynchronise anyway), the statistics are kept. */
void qf_usb_rx_restart(qf_usb_rx *rx);
/* Queue one completed transfer of n bytes (n may be 0). Returns the bytes
 * kept; the rest did not fit and is counted in overruns (the decoder
 * resynchronises at the next delimiter, the CRC rejects a merged frame). */
size_t qf_usb_rx_transfer(qf_usb_rx *rx, const uint8_t *data, size_t n);
/* Next decoded pose from the queued bytes: 1 with *pose written, 0 none. */
int qf_usb_rx_next(qf_usb_rx *rx, qf_wire_pose *pose);
/* Length to send for n bytes ending on a delimiter, so that the transfer is
 * never an exact multiple of max_packet (n, or n + 1 with one more 0x00).
 * The caller's buffer needs room for one byte more than n. */
size_t qf_usb_tx_length(size_t n, size_t max_packet);

#ifdef __cplusplus
}
#endif
#endif
