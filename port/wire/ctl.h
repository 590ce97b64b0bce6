/* SPDX-License-Identifier: MIT */
/*
 * Control frames of the qfilter wire format (docs/wire-format.md, "Control
 * frames"): a host sets a device's filter chain from settings text, resets
 * it, or asks for the link's statistics; the device answers every control
 * frame with an acknowledgement. Same byte stream as the pose frames (COBS,
 * 0x00 delimiters), told apart by byte 0: a pose frame starts with its
 * version (1), a control frame with QF_CTL_TYPE. A receiver that knows only
 * pose frames drops a control frame as a length or format error (its checks:
 * length, CRC, version), so the two kinds mix on one link.
 *
 * Frame (little-endian, QF_CTL_MIN..QF_CTL_MAX bytes):
 *   0  u8   type QF_CTL_TYPE (0xC1: control, layout version 1)
 *   1  u8   device id
 *   2  u8   op (QF_CTL_OP_*); an acknowledgement has bit 7 set
 *   3  u8   request: flags (QF_CTL_F_*); acknowledgement: status (QF_CTL_ST_*
 *           or a qf_status value)
 *   4  u16  token: chosen by the host, echoed in the acknowledgement
 *   6  u16  offset: CONFIGURE: byte offset of this chunk in the settings text
 *   8  ...  payload, 0..QF_CTL_PAYLOAD_MAX bytes
 *   n-4 u32 CRC-32C of bytes 0..n-5
 * Pure functions on bytes, like wire.h.
 */
#ifndef QF_WIRE_CTL_H
#define QF_WIRE_CTL_H

#include <stddef.h>
#include <stdint.h>

#include "wire.h"

#ifdef __cplusplus
extern "C" {
#endif

#define QF_CTL_TYPE        0xC1u
#define QF_CTL_HEADER      8u
#define QF_CTL_MIN         (QF_CTL_HEADER + 4u)
#define QF_CTL_MAX         QF_WIRE_STREAM_MAX        /* 64: what the stream decoder keeps */
#define QF_CTL_PAYLOAD_MAX (QF_CTL_MAX - QF_CTL_MIN) /* 52 */
/* Settings text a device assembles from CONFIGURE chunks (NUL excluded). */
#define QF_CTL_TEXT_MAX 255u

/* Requests (host -> device); the acknowledgement is op | QF_CTL_ACK. */
#define QF_CTL_OP_CONFIGURE 1u /* payload: a chunk of settings text at offset */
#define QF_CTL_OP_RESET     2u /* restart the device's chain (qf_chain_reset) */
#define QF_CTL_OP_STATS     3u /* ack payload: QF_CTL_STATS_COUNT u32 counters */
#define QF_CTL_OP_PROFILE   4u /* ack payload: QF_CTL_PROF_COUNT u32; the figures restart */
#define QF_CTL_ACK          0x80u

/* CONFIGURE flags: the last chunk; the device parses and applies the text */
#define QF_CTL_F_LAST  0x01u
#define QF_CTL_F_KNOWN 0x01u

/* Acknowledgement status: a qf_status (QF_OK = 0, QF_ERR_PARAM = 17: the
 * settings did not parse or init; the running chain is untouched), or: */
#define QF_CTL_ST_MORE     0x80u /* CONFIGURE chunk stored, waiting for the last */
#define QF_CTL_ST_DEVICE   0x81u /* device id beyond the device's maximum */
#define QF_CTL_ST_OP       0x82u /* unknown op or flags */
#define QF_CTL_ST_SEQUENCE 0x83u /* chunk offset not where the text ends, or text too long */

/* Statistics of a STATS acknowledgement: u32 each, in this order. */
enum {
    QF_CTL_STAT_FRAMES_IN = 0, /* pose frames decoded (CRC good) */
    QF_CTL_STAT_FRAMES_OUT,    /* filtered frames queued whole for transmission */
    QF_CTL_STAT_CRC,           /* CRC errors */
    QF_CTL_STAT_COBS,          /* COBS errors */
    QF_CTL_STAT_LENGTH,        /* length errors */
    QF_CTL_STAT_FORMAT,        /* version / reserved flags errors */
    QF_CTL_STAT_OVERSIZE,      /* longer than QF_WIRE_STREAM_MAX */
    QF_CTL_STAT_RESYNCS,       /* frames dropped at a delimiter (sum of the above) */
    QF_CTL_STAT_OUT_DROPS,     /* answers dropped whole: transmit queue full */
    QF_CTL_STAT_REJECTED,      /* samples the guard rejected (answered, reject_*) */
    QF_CTL_STAT_RX_OVERFLOW,   /* bytes lost: receive ring full */
    QF_CTL_STAT_CONTROL,       /* control frames decoded */
    QF_CTL_STAT_WORST_UNITS,   /* worst instructions per frame (first byte in to last out) */
    QF_CTL_STATS_COUNT
};

/* Cost per frame of a PROFILE acknowledgement: u32 each, instructions (core
 * cycles on a board with a cycle counter), over the frames answered since
 * the last PROFILE request; a frame = from the receive interrupt of its first
 * byte to the last byte of its answer handed to the UART, idle excluded; io =
 * frame minus the chain step; means times 10. */
enum {
    QF_CTL_PROF_FRAMES = 0,
    QF_CTL_PROF_MIN,
    QF_CTL_PROF_MAX,
    QF_CTL_PROF_MEAN_X10,
    QF_CTL_PROF_IO_MIN,
    QF_CTL_PROF_IO_MAX,
    QF_CTL_PROF_IO_MEAN_X10,
    QF_CTL_PROF_STEP_MIN,
    QF_CTL_PROF_STEP_MAX,
    QF_CTL_PROF_STEP_MEAN_X10,
    QF_CTL_PROF_COUNT
};

typedef struct qf_ctl_frame {
    uint8_t device;
    uint8_t op;
    uint8_t flags_status; /* request: QF_CTL_F_*; acknowledgement: status */
    uint16_t token;
    uint16_t offset;
    uint8_t len; /* payload bytes */
    uint8_t payload[QF_CTL_PAYLOAD_MAX];
} qf_ctl_frame;

/* Encode into out (cap bytes); returns the frame length or 0 (NULL, cap too
 * small, len above QF_CTL_PAYLOAD_MAX). */
size_t qf_ctl_encode(const qf_ctl_frame *f, uint8_t *out, size_t cap);
/* Decode n bytes. Checks in order: length (SHORT/LONG), CRC, type
 * (QF_WIRE_ERR_VERSION). On error *f is not written. */
qf_wire_result qf_ctl_decode(const uint8_t *in, size_t n, qf_ctl_frame *f);
/* COBS(frame) 0x00; returns the byte count or 0. */
size_t qf_ctl_encode_serial(const qf_ctl_frame *f, uint8_t *out, size_t cap);

/* Statistics payload helpers (little-endian u32). */
void qf_ctl_put_u32(uint8_t *o, uint32_t v);
uint32_t qf_ctl_get_u32(const uint8_t *i);

/* Kind of the frame qf_wire_stream_feed_any() completed. */
typedef enum qf_wire_kind { QF_WIRE_NONE = 0, QF_WIRE_POSE = 1, QF_WIRE_CONTROL = 2 } qf_wire_kind;

/* Like qf_wire_stream_feed(), but a frame whose byte 0 is QF_CTL_TYPE is
 * decoded as a control frame into *ctl (counted in stats.controls; its
 * errors in the same counters as a pose frame's). */
qf_wire_kind qf_wire_stream_feed_any(qf_wire_stream *s, const uint8_t *data, size_t n, size_t *used,
                                     qf_wire_pose *pose, qf_ctl_frame *ctl);

#ifdef __cplusplus
}
#endif
#endif
