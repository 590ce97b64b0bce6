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

/* The target loads a word from any address (the word loop below). */
#if defined(__ARM_FEATURE_UNALIGNED) || defined(__x86_64__) || defined(__i386__) ||                \
    defined(__aarch64__)
#define QF_COBS_UNALIGNED_WORDS 1
#else
#define QF_COBS_UNALIGNED_WORDS 0
#endif

/* Copy src[0..max) into dst (QF_WIRE_STREAM_MAX bytes) up to the first
 * 0x00; returns its index (the bytes before it copied), or (size_t)-1 if
 * none is in src[0..max) or it lies beyond dst's room. A word at a time
 * where the target loads words from any address (the test for a 0x00 in a
 * word w: (w - 0x01..01) & ~w has a byte's top bit set exactly when w has a
 * zero byte); on Thumb-1 four bytes at a time, whose product (exact in 32
 * bits: 255^4 < 2^32) is 0 only if one of them is. The word with the 0x00
 * goes byte by byte. */
static size_t copy_to_zero(uint8_t *dst, const uint8_t *src, size_t max)
{
    size_t k = 0;
    const size_t words = (max < QF_WIRE_STREAM_MAX ? max : QF_WIRE_STREAM_MAX) & ~(size_t)3u;
#if QF_COBS_UNALIGNED_WORDS
    for (; k != words; k += 4u) {
        uint32_t w;
        memcpy(&w, src + k, sizeof w);
        if ((w - 0x01010101u) & ~w & 0x80808080u) break;
        memcpy(dst + k, &w, sizeof w);
    }
#else
    for (; k != words; k += 4u) {
        const uint32_t a = src[k], b = src[k + 1u], c = src[k + 2u], d = src[k + 3u];
        if (a * b * c * d == 0) break;
        dst[k] = (uint8_t)a;
        dst[k + 1u] = (uint8_t)b;
        dst[k + 2u] = (uint8_t)c;
        dst[k + 3u] = (uint8_t)d;
    }
#endif
    for (; k < max; k++) {
        const uint8_t b = src[k];
        if (b == 0) return k;
        if (k == QF_WIRE_STREAM_MAX) break; /* no room for it */
        dst[k] = b;
    }
    return (size_t)-1;
}

/* The common case at a frame's start: the whole frame and its delimiter in
 * data, well formed and short enough. Decodes it into s->buf (s->len) and
 * returns the bytes it took, delimiter included; anything else (no
 * delimiter in data, a block that does not end on a code byte or the
 * delimiter, a block of 254 bytes (code 0xFF), a frame over
 * QF_WIRE_STREAM_MAX) returns 0 with no state changed but the bytes of
 * s->buf, and the byte loop below takes the frame from its first byte, so
 * the results and counters are those of the byte loop in every case. Two
 * passes, neither with a branch per byte: with no code 0xFF the decoded
 * frame is the bytes after the first code up to the delimiter (the first
 * 0x00), each later code byte replaced by its implied 0x00; so those bytes
 * are copied whole, then the codes are followed from the first (a block's
 * code is its distance to the next code), each one's place zeroed, and
 * they must land on the delimiter. */
static size_t whole_frame(qf_wire_stream *s, const uint8_t *data, size_t n)
{
    if (n < 2u || data[0] == 0) return 0; /* a lone delimiter: the byte loop's idle fill */
    /* the delimiter: at most the buffer's length after the first code */
    const size_t max = n - 1u < sizeof s->buf + 1u ? n - 1u : sizeof s->buf + 1u;
    const size_t len = copy_to_zero(s->buf, data + 1, max);
    if (len == (size_t)-1) return 0;
    const size_t end = len + 1u; /* the delimiter's index in data */
    size_t at = data[0];         /* data[1..end) holds no 0x00: at only grows */
    for (; at < end; at += data[at])
        s->buf[at - 1u] = 0;
    if (at != end) return 0; /* a block runs over the delimiter (or a code 0xFF) */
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
     * back before a delimiter is handled and on return, read again after. */
    size_t len;
    unsigned block;
    int zero_pending, started, discard;
#define LOAD_FRAME_STATE()                                                                         \
    (len = s->len, block = s->block, zero_pending = s->zero_pending, started = s->started,         \
     discard = s->discard)
#define SAVE_FRAME_STATE()                                                                         \
    (s->len = len, s->block = block, s->zero_pending = zero_pending, s->started = started,         \
     s->discard = discard)
    LOAD_FRAME_STATE();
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
                LOAD_FRAME_STATE();
                if (got != QF_WIRE_NONE) break;
                continue;
            }
        }
        const uint8_t b = data[i++];
        if (b == 0) {
            SAVE_FRAME_STATE();
            got = end_frame(s, pose, ctl); /* restarts the frame state */
            LOAD_FRAME_STATE();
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
    SAVE_FRAME_STATE();
    s->stats.bytes += i;
    if (used) *used = i;
    return got;
#undef LOAD_FRAME_STATE
#undef SAVE_FRAME_STATE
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
