/* SPDX-License-Identifier: MIT */
/*
 * The qfilter wire format: one pose per 48-byte frame, and its serial (COBS),
 * CAN and USB mappings. Pure functions on bytes: no I/O, no heap, no global
 * mutable state, every loop bounded by a frame size. The byte layout, the CRC
 * and the reasons behind them are in docs/wire-format.md; this header is the
 * API.
 *
 * Frame (little-endian, 48 bytes):
 *   0  u8   version (QF_WIRE_VERSION)
 *   1  u8   device id
 *   2  u8   flags (QF_WIRE_F_*)
 *   3  u8   status: the qf_status of a filtered frame (QF_WIRE_F_FILTERED);
 *           in a tracker frame the sender's run id (0: none)
 *   4  u32  sequence number, per device, wraps
 *   8  i64  timestamp, ns
 *   16 f32×3 position x, y, z (metres; zero without QF_WIRE_F_POSITION)
 *   28 f32×4 orientation w, x, y, z (scalar first)
 *   44 u32  CRC-32C (Castagnoli) of bytes 0..43
 */
#ifndef QF_WIRE_H
#define QF_WIRE_H

#include <stddef.h>
#include <stdint.h>

#include "qfilter/types.h"

#ifdef __cplusplus
extern "C" {
#endif

#define QF_WIRE_VERSION    1u
#define QF_WIRE_FRAME_SIZE 48u /* bytes of one encoded pose frame */
#define QF_WIRE_CRC_OFFSET 44u /* the CRC covers bytes [0, 44) */

/* Frame flags. Bits 3..7 are reserved, must be 0 (a frame with them set is
 * rejected as QF_WIRE_ERR_FLAGS, so a newer sender is never misread). */
#define QF_WIRE_F_VALID    0x01u /* tracker says tracking is valid */
#define QF_WIRE_F_POSITION 0x02u /* the position field carries a position */
#define QF_WIRE_F_FILTERED 0x04u /* a filter output; status holds its qf_status */
#define QF_WIRE_F_KNOWN    0x07u

/* Run id: the status byte of a tracker frame (QF_WIRE_F_FILTERED clear).
 * A sender that gives one picks a value 1..255 at each start, different
 * from its previous run's (a boot counter, or random), and keeps it for the
 * run; a receiver that sees it change knows the sender restarted (sequence
 * and time start over) from the first frame of the new run, however short
 * the previous run was. QF_WIRE_RUN_NONE (0): not given, as from senders
 * that predate it; the receiver then falls back on the sequence numbers.
 * Receivers that predate it ignore the byte (docs/wire-format.md). */
#define QF_WIRE_RUN_NONE 0u

/* Serial framing: COBS-encoded frame followed by a 0x00 delimiter. */
#define QF_COBS_MAX_OVERHEAD(n) (((n) + 253u) / 254u)
#define QF_WIRE_SERIAL_MAX      (QF_WIRE_FRAME_SIZE + QF_COBS_MAX_OVERHEAD(QF_WIRE_FRAME_SIZE) + 1u)
/* Largest decoded frame the stream decoder keeps; longer ones are counted as
 * oversize and skipped up to the next delimiter. */
#define QF_WIRE_STREAM_MAX 64u

typedef struct qf_wire_pose {
    uint8_t device;
    uint8_t flags;  /* QF_WIRE_F_* */
    uint8_t status; /* qf_status when QF_WIRE_F_FILTERED, else the run id */
    uint32_t seq;
    int64_t t_ns;
    qf_vec3 p;
    qf_quat q;
} qf_wire_pose;

typedef enum qf_wire_result {
    QF_WIRE_OK = 0,
    QF_WIRE_ERR_NULL = 1,    /* a required pointer was NULL */
    QF_WIRE_ERR_SHORT = 2,   /* fewer bytes than a frame / output too small */
    QF_WIRE_ERR_LONG = 3,    /* more bytes than a frame */
    QF_WIRE_ERR_CRC = 4,     /* CRC mismatch */
    QF_WIRE_ERR_VERSION = 5, /* unknown version */
    QF_WIRE_ERR_FLAGS = 6,   /* reserved flag bits set */
    QF_WIRE_ERR_COBS = 7     /* malformed COBS block */
} qf_wire_result;

/* Short name of a result ("ok", "crc", ...). */
const char *qf_wire_result_str(qf_wire_result r);

/* CRC-32C (reflected polynomial 0x82F63B78, init and xorout 0xFFFFFFFF):
 * check value of "123456789" is 0xE3069283. qf_wire_crc32c_update() chains:
 * crc = qf_wire_crc32c_update(0, a, na); crc = qf_wire_crc32c_update(crc, b, nb)
 * equals qf_wire_crc32c(ab). */
uint32_t qf_wire_crc32c_update(uint32_t crc, const uint8_t *data, size_t n);
uint32_t qf_wire_crc32c(const uint8_t *data, size_t n);

/* Encode one pose into out[0..QF_WIRE_FRAME_SIZE). cap is the room in out.
 * Reserved flag bits are an error (QF_WIRE_ERR_FLAGS), as is cap too small
 * (QF_WIRE_ERR_SHORT). Floats are copied bit for bit (NaN payloads too). */
qf_wire_result qf_wire_encode(const qf_wire_pose *pose, uint8_t *out, size_t cap);
/* Decode exactly one frame of n bytes. Checks in order: length (SHORT/LONG),
 * CRC, version, reserved flags. On error *pose is not written. */
qf_wire_result qf_wire_decode(const uint8_t *in, size_t n, qf_wire_pose *pose);

/* COBS (Cheshire & Baker 1999). Encoded data holds no 0x00, so 0x00 can
 * delimit frames. qf_cobs_encode writes the encoding of in[0..n) (without a
 * delimiter) and returns its length, or 0 if cap is too small (the encoding
 * of n bytes is at most n + QF_COBS_MAX_OVERHEAD(n) bytes, and at least 1).
 * qf_cobs_decode inverts it; returns the decoded length, or -1 if the input
 * is malformed (a 0x00 byte, a block running past the end) or cap is too
 * small. */
size_t qf_cobs_encode(const uint8_t *in, size_t n, uint8_t *out, size_t cap);
long qf_cobs_decode(const uint8_t *in, size_t n, uint8_t *out, size_t cap);

/* One pose as it goes on a serial line: COBS(frame) 0x00. Returns the byte
 * count (at most QF_WIRE_SERIAL_MAX) or 0 on error (bad flags, cap small). */
size_t qf_wire_encode_serial(const qf_wire_pose *pose, uint8_t *out, size_t cap);

/* Streaming decoder for a COBS byte stream (serial, USB bulk, UDP
 * datagrams concatenated). Feed it any chunks; it decodes COBS on the fly
 * into a fixed buffer, and at each 0x00 delimiter decodes the frame. A bad
 * frame is counted and skipped: the next delimiter resynchronises, so a
 * damaged or lost byte costs the frame it belongs to (two when the damaged
 * byte is the delimiter between them), never the stream. */
typedef struct qf_wire_stream_stats {
    uint64_t bytes;         /* bytes fed */
    uint64_t frames;        /* frames decoded and passed the checks */
    uint64_t crc_errors;    /* right length, CRC mismatch */
    uint64_t length_errors; /* decoded length not QF_WIRE_FRAME_SIZE */
    uint64_t format_errors; /* version or reserved flags wrong (CRC good) */
    uint64_t cobs_errors;   /* malformed COBS (block ran over a delimiter) */
    uint64_t oversize;      /* longer than QF_WIRE_STREAM_MAX (counted at the delimiter) */
    uint64_t resyncs;       /* frames discarded for any of the reasons above
                               (their sum), i.e. restarts at a delimiter */
    uint64_t controls;      /* control frames decoded (ctl.h, feed_any only) */
} qf_wire_stream_stats;

typedef struct qf_wire_stream {
    uint8_t buf[QF_WIRE_STREAM_MAX];
    size_t len;         /* decoded bytes of the current frame */
    unsigned block;     /* data bytes left in the current COBS block */
    int zero_pending;   /* the current block ends with an implied 0x00 */
    int started;        /* at least one byte of the current frame seen */
    int discard;        /* current frame already bad: skip to the delimiter */
    qf_wire_result why; /* reason for discarding (QF_WIRE_OK: oversize) */
    qf_wire_stream_stats stats;
} qf_wire_stream;

void qf_wire_stream_init(qf_wire_stream *s);
/* Consume bytes from data[0..n) until one pose is complete or the data is
 * used up. Returns 1 with *pose written when a pose was decoded, else 0;
 * *used is the number of bytes consumed (call again with the rest). */
int qf_wire_stream_feed(qf_wire_stream *s, const uint8_t *data, size_t n, size_t *used,
                        qf_wire_pose *pose);

/* The sender's run id of a tracker frame; QF_WIRE_RUN_NONE for a filtered
 * frame (its status byte is a qf_status) or a sender that gives none. */
uint8_t qf_wire_run_id(const qf_wire_pose *w);

/* Conversion between a wire pose and the library's sample/pose types. */
/* Tracker frame -> filter input: t, q, p (QF_SAMPLE_POSITION if the
 * position flag is set), QF_SAMPLE_LOST if the valid flag is clear. */
void qf_wire_to_sample(const qf_wire_pose *w, qf_sample *s);
/* Filter output -> filtered frame (QF_WIRE_F_FILTERED | VALID, the status,
 * QF_WIRE_F_POSITION if with_position). */
void qf_wire_from_output(qf_wire_pose *w, uint8_t device, uint32_t seq, int64_t t_ns,
                         const qf_pose *out, qf_status status, int with_position);

#ifdef __cplusplus
}
#endif
#endif
