/* SPDX-License-Identifier: MIT */
/* COBS framing and the streaming frame decoder (wire.h). */
#include <string.h>

#include "ctl.h"
#include "wire.h"

size_t qf_cobs_encode(const uint8_t *in, size_t n, uint8_t *out, size_t cap)
{
    if ((!in && n) || !out || cap == 0) return 0;
    size_t code_at = 0, o = 1;
    uint8_t code = 1;
    if (n < 0xFEu && cap > n) {
        /* Fewer than 254 bytes (every frame of wire.h / ctl.h): no block
         * can fill up, and the output (n + 1 bytes) fits: the loop below
         * without its bounds and block-length checks, same bytes. */
        /* pointers only: a block's code is the distance from its code
         * byte to the next one */
        uint8_t *cp = out, *op = out + 1;
        for (const uint8_t *ip = in, *const end = in + n; ip != end; ip++) {
            const uint8_t b = *ip;
            if (b != 0) {
                *op++ = b;
            } else {
                *cp = (uint8_t)(op - cp);
                cp = op++;
            }
        }
        *cp = (uint8_t)(op - cp);
        return (size_t)(op - out);
    }
    for (size_t i = 0; i < n; i++) {
        if (in[i] == 0) {
            out[code_at] = code;
            code = 1;
            code_at = o++;
            if (o > cap) return 0;
            continue;
        }
        if (o >= cap) return 0;
        out[o++] = in[i];
        code++;
        /* A full block of 254 data bytes has no implied zero: start a new
         * block, unless the input ends here (then the block is complete). */
        if (code == 0xFF && i + 1 < n) {
            out[code_at] = code;
            code = 1;
            code_at = o++;
            if (o > cap) return 0;
        }
    }
    out[code_at] = code;
    return o;
}

long qf_cobs_decode(const uint8_t *in, size_t n, uint8_t *out, size_t cap)
{
    if ((!in && n) || (!out && cap)) return -1;
    size_t i = 0, o = 0;
    while (i < n) {
        uint8_t code = in[i++];
        if (code == 0) return -1;
        if (i + (size_t)(code - 1) > n) return -1;
        for (uint8_t k = 1; k < code; k++) {
            if (in[i] == 0 || o >= cap) return -1;
            out[o++] = in[i++];
        }
        if (code != 0xFF && i < n) {
            if (o >= cap) return -1;
            out[o++] = 0;
        }
    }
    return (long)o;
}

void qf_wire_stream_init(qf_wire_stream *s)
{
    if (!s) return;
    s->len = 0;
    s->block = 0;
    s->zero_pending = 0;
    s->started = 0;
    s->discard = 0;
    s->why = QF_WIRE_OK;
    s->stats = (qf_wire_stream_stats){0};
}

static void frame_restart(qf_wire_stream *s)
{
    s->len = 0;
    s->block = 0;
    s->zero_pending = 0;
    s->started = 0;
    s->discard = 0;
    s->why = QF_WIRE_OK;
}

static void count_bad(qf_wire_stream *s, qf_wire_result why)
{
    switch (why) {
    case QF_WIRE_ERR_CRC:
        s->stats.crc_errors++;
        break;
    case QF_WIRE_ERR_SHORT:
    case QF_WIRE_ERR_LONG:
        s->stats.length_errors++;
        break;
    case QF_WIRE_ERR_VERSION:
    case QF_WIRE_ERR_FLAGS:
        s->stats.format_errors++;
        break;
    case QF_WIRE_ERR_COBS:
        s->stats.cobs_errors++;
        break;
    case QF_WIRE_OK:
        s->stats.oversize++;
        break; /* discarded without a decode error */
    case QF_WIRE_ERR_NULL:
        break;
    }
    s->stats.resyncs++;
}

/* Delimiter: finish the current frame. Returns the kind decoded: a pose
 * into *pose, or (when ctl is not NULL) a control frame into *ctl. */
static qf_wire_kind end_frame(qf_wire_stream *s, qf_wire_pose *pose, qf_ctl_frame *ctl)
{
    qf_wire_kind got = QF_WIRE_NONE;
    if (!s->started) return QF_WIRE_NONE; /* 0x00 0x00: an empty frame is idle fill */
    if (s->discard) {
        count_bad(s, s->why);
    } else if (s->block != 0) {
        count_bad(s, QF_WIRE_ERR_COBS); /* the block promised more bytes */
    } else if (ctl && s->len > 0 && s->buf[0] == QF_CTL_TYPE) {
        qf_wire_result r = qf_ctl_decode(s->buf, s->len, ctl);
        if (r == QF_WIRE_OK) {
            s->stats.controls++;
            got = QF_WIRE_CONTROL;
        } else {
            count_bad(s, r);
        }
    } else {
        qf_wire_result r = qf_wire_decode(s->buf, s->len, pose);
        if (r == QF_WIRE_OK) {
            s->stats.frames++;
            got = QF_WIRE_POSE;
        } else {
            count_bad(s, r);
        }
    }
    frame_restart(s);
    return got;
}

/* Copy n bytes from src to dst; 0 if one of them is 0x00 (then dst holds
 * some of them), else 1. A word at a time where the target loads words from
 * any address (the test for a zero byte in a word: (w - 0x01..01) & ~w has
 * the top bit of a byte set for the lowest zero byte, and none without
 * one); on Thumb-1 four bytes at a time, whose product (exact in 32 bits:
 * 255^4 < 2^32) is 0 only if one of them is. */
#if defined(__ARM_FEATURE_UNALIGNED) || defined(__x86_64__) || defined(__i386__) ||                \
    defined(__aarch64__)
#define QF_COBS_UNALIGNED_WORDS 1
#else
#define QF_COBS_UNALIGNED_WORDS 0
#endif

static int copy_nonzero(uint8_t *dst, const uint8_t *src, size_t n)
{
#if QF_COBS_UNALIGNED_WORDS
    uint32_t z = 0;
    for (; n >= 4u; n -= 4u, src += 4, dst += 4) {
        uint32_t w;
        memcpy(&w, src, sizeof w);
        memcpy(dst, &w, sizeof w);
        z |= (w - 0x01010101u) & ~w;
    }
    if (z & 0x80808080u) return 0;
#else
    for (; n >= 4u; n -= 4u, src += 4, dst += 4) {
        const uint32_t a = src[0], b = src[1], c = src[2], d = src[3];
        dst[0] = (uint8_t)a;
        dst[1] = (uint8_t)b;
        dst[2] = (uint8_t)c;
        dst[3] = (uint8_t)d;
        if (a * b * c * d == 0) return 0;
    }
#endif
    for (; n; n--) {
        const uint8_t b = *src++;
        if (b == 0) return 0;
        *dst++ = b;
    }
    return 1;
}

/* The common case at a frame's start: the whole frame and its delimiter in
 * data, well formed and short enough. Decodes it into s->buf (s->len) and
 * returns the bytes it took, delimiter included; anything else (no
 * delimiter in data, a 0x00 inside a block, a block of 254 bytes (code
 * 0xFF), a frame over QF_WIRE_STREAM_MAX) returns 0 with no state changed
 * but the bytes of s->buf, and the byte loop below takes the frame from its
 * first byte, so the results and counters are those of the byte loop in
 * every case. Three passes, none per byte with a branch: the code bytes are
 * followed to the delimiter (a block's code is its distance to the next
 * code); with no code 0xFF the decoded frame is the bytes after the first
 * code, each later code byte replaced by its implied 0x00, so the bytes
 * data[1..end) are copied whole (and must hold no 0x00), then the codes'
 * places are zeroed. */
static size_t whole_frame(qf_wire_stream *s, const uint8_t *data, size_t n)
{
    size_t end = 0;                       /* the next code byte, at last the delimiter */
    if (n == 0 || data[0] == 0) return 0; /* a lone delimiter: the byte loop's idle fill */
    do {
        const unsigned code = data[end]; /* not 0 */
        if (code == 0xFFu) return 0;     /* no implied zero: the byte loop */
        end += code;
        /* the decoded length is end - 1 at the delimiter */
        if (end >= n || end > sizeof s->buf + 1u) return 0;
    } while (data[end] != 0);
    const size_t len = end - 1u;
    if (!copy_nonzero(s->buf, data + 1, len)) return 0; /* the frame ends inside a block */
    for (size_t at = data[0]; at < end; at += data[at])
        s->buf[at - 1u] = 0;
    s->len = len;
    return end + 1u;
}

static qf_wire_kind feed(qf_wire_stream *s, const uint8_t *data, size_t n, size_t *used,
                         qf_wire_pose *pose, qf_ctl_frame *ctl)
{
    size_t i = 0;
    qf_wire_kind got = QF_WIRE_NONE;
    if (!s || !pose || (!data && n)) {
        if (used) *used = 0;
        return QF_WIRE_NONE;
    }
    /* The frame's state in locals (registers) for the byte loop, stored
     * back before a delimiter is handled and on return. */
    size_t len = s->len;
    unsigned block = s->block;
    int zero_pending = s->zero_pending, started = s->started, discard = s->discard;
    while (i < n) {
        if (!started) { /* a frame's first byte: try it whole */
            const size_t k = whole_frame(s, data + i, n - i);
            if (k) {
                i += k;
                s->block = 0;
                s->zero_pending = 0;
                s->started = 1;
                s->discard = 0;
                got = end_frame(s, pose, ctl); /* restarts the frame state */
                len = s->len;
                block = s->block;
                zero_pending = s->zero_pending;
                started = s->started;
                discard = s->discard;
                if (got != QF_WIRE_NONE) break;
                continue;
            }
        }
        const uint8_t b = data[i++];
        if (b == 0) {
            s->len = len;
            s->block = block;
            s->zero_pending = zero_pending;
            s->started = started;
            s->discard = discard;
            got = end_frame(s, pose, ctl); /* restarts the frame state */
            len = s->len;
            block = s->block;
            zero_pending = s->zero_pending;
            started = s->started;
            discard = s->discard;
            if (got != QF_WIRE_NONE) break;
            continue;
        }
        started = 1;
        if (discard) continue;
        if (block == 0) { /* a code byte */
            if (zero_pending) {
                if (len < sizeof s->buf)
                    s->buf[len++] = 0;
                else
                    discard = 1; /* counted as oversize at the delimiter */
            }
            block = (unsigned)b - 1u;
            zero_pending = b != 0xFF;
        } else {
            if (len < sizeof s->buf)
                s->buf[len++] = b;
            else
                discard = 1;
            block--;
            /* the rest of the block in one run: up to its end, a 0x00 (the
             * delimiter, above), the end of the data or of the buffer (the
             * byte that would overflow takes the path above); after a
             * discard len is at the end, so nothing is copied */
            size_t k = n - i;
            if (k > block) k = block;
            if (k > sizeof s->buf - len) k = sizeof s->buf - len;
            const uint8_t *src = data + i;
            uint8_t *dst = s->buf + len;
            size_t j = 0;
            while (j < k && src[j] != 0) {
                dst[j] = src[j];
                j++;
            }
            len += j;
            block -= (unsigned)j;
            i += j;
        }
    }
    s->len = len;
    s->block = block;
    s->zero_pending = zero_pending;
    s->started = started;
    s->discard = discard;
    s->stats.bytes += i;
    if (used) *used = i;
    return got;
}

int qf_wire_stream_feed(qf_wire_stream *s, const uint8_t *data, size_t n, size_t *used,
                        qf_wire_pose *pose)
{
    return feed(s, data, n, used, pose, NULL) == QF_WIRE_POSE;
}

qf_wire_kind qf_wire_stream_feed_any(qf_wire_stream *s, const uint8_t *data, size_t n, size_t *used,
                                     qf_wire_pose *pose, qf_ctl_frame *ctl)
{
    if (!ctl) {
        if (used) *used = 0;
        return QF_WIRE_NONE;
    }
    return feed(s, data, n, used, pose, ctl);
}
