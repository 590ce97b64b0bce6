/* SPDX-License-Identifier: MIT */
/* libFuzzer target: COBS and the streaming frame decoder. The input is fed
 * whole, in chunks whose sizes come from the first byte and a byte at a
 * time; the decoded poses and counters must not depend on the chunking, every decoded pose must
 * survive a re-encode, the counters must add up, and COBS decode/encode must be inverse. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "ctl.h"
#include "wire.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define MAX_POSES 512

static size_t run(const uint8_t *d, size_t n, size_t chunk, qf_wire_pose *got, qf_wire_stream *s)
{
    size_t k = 0;
    qf_wire_stream_init(s);
    for (size_t off = 0; off < n;) {
        size_t len = n - off < chunk ? n - off : chunk;
        while (len) {
            size_t used = 0;
            qf_wire_pose p;
            if (qf_wire_stream_feed(s, d + off, len, &used, &p)) {
                if (k < MAX_POSES) got[k] = p;
                k++;
            }
            if (used == 0 || used > len) abort();
            off += used;
            len -= used;
        }
    }
    return k;
}

/* The same bytes through qf_wire_stream_feed_any: the same poses in the same
 * order; a frame the pose-only decoder dropped is a control frame here or
 * dropped here too; every control frame re-encodes to a frame that decodes
 * to itself. */
static void check_any(const uint8_t *d, size_t n, const qf_wire_pose *poses, size_t kposes,
                      const qf_wire_stream_stats *plain)
{
    qf_wire_stream s;
    qf_wire_stream_init(&s);
    size_t k = 0;
    for (size_t off = 0; off < n;) {
        size_t used = 0;
        qf_wire_pose p;
        qf_ctl_frame c, c2;
        qf_wire_kind kind = qf_wire_stream_feed_any(&s, d + off, n - off, &used, &p, &c);
        if (used == 0 || used > n - off) abort();
        off += used;
        if (kind == QF_WIRE_POSE) {
            const qf_wire_pose *w = &poses[k < MAX_POSES ? k : 0];
            if (k < MAX_POSES &&
                (p.device != w->device || p.flags != w->flags || p.status != w->status ||
                 p.seq != w->seq || p.t_ns != w->t_ns || memcmp(&p.p, &w->p, sizeof p.p) != 0 ||
                 memcmp(&p.q, &w->q, sizeof p.q) != 0))
                abort(); /* field by field: the struct has padding */
            k++;
        } else if (kind == QF_WIRE_CONTROL) {
            uint8_t enc[QF_CTL_MAX];
            size_t m = qf_ctl_encode(&c, enc, sizeof enc);
            if (m == 0 || qf_ctl_decode(enc, m, &c2) != QF_WIRE_OK) abort();
            if (c2.device != c.device || c2.op != c.op || c2.flags_status != c.flags_status ||
                c2.token != c.token || c2.offset != c.offset || c2.len != c.len ||
                memcmp(c2.payload, c.payload, c.len) != 0)
                abort();
        }
    }
    if (k != kposes || s.stats.frames != plain->frames) abort();
    if (s.stats.resyncs + s.stats.controls != plain->resyncs) abort();
    if (s.stats.bytes != plain->bytes) abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static qf_wire_pose a[MAX_POSES], b[MAX_POSES], c1[MAX_POSES];
    if (size == 0) return 0;
    size_t chunk = (size_t)data[0] % 61 + 1;
    data++, size--;
    qf_wire_stream s1, s2;
    size_t ka = run(data, size, size ? size : 1, a, &s1);
    size_t kb = run(data, size, chunk, b, &s2);
    if (ka != kb || memcmp(&s1.stats, &s2.stats, sizeof s1.stats) != 0) abort();
    /* a byte at a time: the byte loop alone (the whole-frame pass needs the
     * frame and its delimiter in one call), the same poses and counters */
    qf_wire_stream s3;
    size_t kc = run(data, size, 1, c1, &s3);
    if (ka != kc || memcmp(&s1.stats, &s3.stats, sizeof s1.stats) != 0) abort();
    size_t m = ka < MAX_POSES ? ka : MAX_POSES;
    for (size_t i = 0; i < m; i++) {
        if (memcmp(&a[i], &b[i], sizeof a[i]) != 0 || memcmp(&a[i], &c1[i], sizeof a[i]) != 0)
            abort();
        uint8_t ser[QF_WIRE_SERIAL_MAX];
        if (qf_wire_encode_serial(&a[i], ser, sizeof ser) == 0) abort();
    }
    size_t zeros = 0;
    for (size_t i = 0; i < size; i++)
        zeros += data[i] == 0;
    if (s1.stats.bytes != size || s1.stats.frames != ka) abort();
    check_any(data, size, a, ka, &s1.stats);
    if (s1.stats.frames + s1.stats.resyncs > zeros) abort();
    if (s1.stats.crc_errors + s1.stats.length_errors + s1.stats.format_errors +
            s1.stats.cobs_errors + s1.stats.oversize !=
        s1.stats.resyncs)
        abort();
    /* plain COBS: decode(encode(x)) == x; encode(decode(y)) decodes to decode(y) */
    static uint8_t enc[4096 + 32], dec[4096], dec2[4096];
    size_t n = size < 4096 ? size : 4096;
    size_t e = qf_cobs_encode(data, n, enc, sizeof enc);
    if (e == 0 || e > n + QF_COBS_MAX_OVERHEAD(n) + 1 || memchr(enc, 0, e)) abort();
    if (qf_cobs_decode(enc, e, dec, sizeof dec) != (long)n || memcmp(dec, data, n) != 0) abort();
    long d = qf_cobs_decode(data, n, dec, sizeof dec);
    if (d >= 0) {
        e = qf_cobs_encode(dec, (size_t)d, enc, sizeof enc);
        if (e == 0 || qf_cobs_decode(enc, e, dec2, sizeof dec2) != d ||
            memcmp(dec, dec2, (size_t)d) != 0)
            abort();
    }
    return 0;
}
