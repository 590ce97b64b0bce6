/* SPDX-License-Identifier: MIT */
/* The wire codec (port/wire): CRC-32C check values, frame layout and round
 * trips, truncated/oversize/corrupted frames, COBS reference vectors and
 * edge cases (254-byte runs), the streaming decoder's resync and counters,
 * CAN fragmentation and reassembly, the USB receive queue and ZLP rule. */
#include "testutil.h"

#include <string.h>

#include "wire.h"
#include "can.h"
#include "ctl.h"
#include "usb.h"

static qf_wire_pose sample_pose(uint8_t dev, uint32_t seq)
{
    qf_wire_pose p;
    memset(&p, 0, sizeof p);
    p.device = dev;
    p.flags = QF_WIRE_F_VALID | QF_WIRE_F_POSITION;
    p.seq = seq;
    p.t_ns = 1234567890123LL + (int64_t)seq * 1000000;
    p.p.x = 0.25f;
    p.p.y = -1.5f;
    p.p.z = 3.0f + (float)seq;
    p.q.w = 0.5f;
    p.q.x = -0.5f;
    p.q.y = 0.5f;
    p.q.z = (float)dev * 0.01f;
    return p;
}

static int same_pose(const qf_wire_pose *a, const qf_wire_pose *b)
{
    /* bitwise: NaN payloads must survive too */
    return a->device == b->device && a->flags == b->flags && a->status == b->status &&
           a->seq == b->seq && a->t_ns == b->t_ns && memcmp(&a->p, &b->p, sizeof a->p) == 0 &&
           memcmp(&a->q, &b->q, sizeof a->q) == 0;
}

/* ---- CRC-32C --------------------------------------------------------------- */
static void test_crc_check_value(void **state)
{
    const uint8_t check[] = "123456789";
    assert_int_equal(qf_wire_crc32c(check, 9), 0xE3069283u); /* the catalogue's check value */
    assert_int_equal(qf_wire_crc32c(check, 0), 0u);
    /* RFC 3720 (iSCSI) B.4: 32 bytes of zeros, of 0xFF, and 0..31 ascending */
    uint8_t buf[32];
    memset(buf, 0, sizeof buf);
    assert_int_equal(qf_wire_crc32c(buf, 32), 0x8A9136AAu);
    memset(buf, 0xFF, sizeof buf);
    assert_int_equal(qf_wire_crc32c(buf, 32), 0x62A8AB43u);
    for (int i = 0; i < 32; i++)
        buf[i] = (uint8_t)i;
    assert_int_equal(qf_wire_crc32c(buf, 32), 0x46DD794Eu);
    uint32_t c = qf_wire_crc32c_update(0, check, 4);
    c = qf_wire_crc32c_update(c, check + 4, 5);
    assert_int_equal(c, 0xE3069283u);
}

/* The slicing-by-4 CRC takes words where the data is aligned and bytes
 * around them: every start offset 0..7 and length 0..100 against the
 * bitwise definition (reflected 0x82F63B78, init/xorout 0xFFFFFFFF). */
static uint32_t crc_bitwise(const uint8_t *d, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; i++) {
        c ^= d[i];
        for (int k = 0; k < 8; k++)
            c = (c & 1u) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
    }
    return ~c;
}

static void test_crc_alignments(void **state)
{
    uint32_t words[28]; /* aligned storage; offsets 0..7 into it */
    uint8_t *buf = (uint8_t *)words;
    uint64_t rng = 0x243F6A8885A308D3ull;
    for (size_t i = 0; i < sizeof words; i++)
        buf[i] = (uint8_t)(tu_rand(&rng) * 256.0);
    for (size_t off = 0; off < 8; off++) {
        for (size_t n = 0; n + off <= 100; n++) {
            const uint32_t want = crc_bitwise(buf + off, n);
            assert_int_equal(qf_wire_crc32c(buf + off, n), want);
            const size_t half = n / 3; /* chained across an odd split */
            assert_int_equal(
                qf_wire_crc32c_update(qf_wire_crc32c(buf + off, half), buf + off + half, n - half),
                want);
        }
    }
}

/* Encode and decode through aligned (words) and unaligned (bytes) buffers:
 * the same bytes, the same pose. */
static void test_frame_unaligned(void **state)
{
    uint32_t store[2][16];
    uint64_t rng = 0x13198A2E03707344ull;
    for (int i = 0; i < 200; i++) {
        qf_wire_pose p, d;
        memset(&p, 0, sizeof p);
        p.device = (uint8_t)(i * 13);
        p.flags = (uint8_t)(i & QF_WIRE_F_KNOWN);
        p.status = (uint8_t)i;
        p.seq = (uint32_t)(tu_rand(&rng) * 4294967296.0);
        p.t_ns = (int64_t)(tu_rand(&rng) * 9.0e18) - 4500000000000000000LL;
        p.p.x = (float)tu_rand(&rng);
        p.q.w = 1.0f;
        p.q.z = (float)-tu_rand(&rng);
        uint8_t *a = (uint8_t *)store[0];
        uint8_t *u = (uint8_t *)store[1] + 1 + i % 3;
        assert_int_equal(qf_wire_encode(&p, a, QF_WIRE_FRAME_SIZE), QF_WIRE_OK);
        assert_int_equal(qf_wire_encode(&p, u, QF_WIRE_FRAME_SIZE), QF_WIRE_OK);
        assert_memory_equal(a, u, QF_WIRE_FRAME_SIZE);
        assert_int_equal(crc_bitwise(a, 44),
                         a[44] | a[45] << 8 | a[46] << 16 | (uint32_t)a[47] << 24);
        assert_int_equal(qf_wire_decode(u, QF_WIRE_FRAME_SIZE, &d), QF_WIRE_OK);
        assert_memory_equal(&d.q, &p.q, sizeof p.q);
        assert_int_equal(d.t_ns, p.t_ns);
        assert_int_equal(d.seq, p.seq);
        u[5] ^= 0x10; /* one bit: the CRC catches it on the byte path too */
        assert_int_equal(qf_wire_decode(u, QF_WIRE_FRAME_SIZE, &d), QF_WIRE_ERR_CRC);
        a[5] ^= 0x10;
        assert_int_equal(qf_wire_decode(a, QF_WIRE_FRAME_SIZE, &d), QF_WIRE_ERR_CRC);
    }
}

/* ---- frame ------------------------------------------------------------------ */
static void test_frame_layout(void **state)
{
    qf_wire_pose p;
    memset(&p, 0, sizeof p);
    p.device = 0xAB;
    p.flags = QF_WIRE_F_FILTERED | QF_WIRE_F_VALID;
    p.status = QF_RESET_GAP;
    p.seq = 0x04030201u;
    p.t_ns = -2;   /* two's complement little-endian: FE FF .. FF */
    p.p.x = 1.0f;  /* 0x3F800000 */
    p.q.w = -2.0f; /* 0xC0000000 */
    uint8_t b[QF_WIRE_FRAME_SIZE];
    assert_int_equal(qf_wire_encode(&p, b, sizeof b), QF_WIRE_OK);
    const uint8_t head[] = {1,    0xAB, 0x05, 3,    1,    2,    3, 4, 0xFE, 0xFF,
                            0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0, 0, 0x80, 0x3F};
    assert_memory_equal(b, head, sizeof head);
    const uint8_t qw[] = {0, 0, 0, 0xC0};
    assert_memory_equal(b + 28, qw, 4);
    uint32_t crc = qf_wire_crc32c(b, 44);
    assert_int_equal(b[44] | b[45] << 8 | b[46] << 16 | (uint32_t)b[47] << 24, crc);
}

static void test_frame_round_trip(void **state)
{
    uint64_t rng = 0x9E3779B97F4A7C15ull;
    const int64_t times[] = {0, 1, -1, INT64_MAX, INT64_MIN, 1700000000123456789LL};
    for (int i = 0; i < 2000; i++) {
        qf_wire_pose p, d;
        uint32_t bits[7];
        for (int k = 0; k < 7; k++)
            bits[k] = (uint32_t)(tu_rand(&rng) * 4294967296.0);
        memset(&p, 0, sizeof p);
        memcpy(&p.p, bits, 12); /* any bit pattern: NaN, Inf, denormals */
        memcpy(&p.q, bits + 3, 16);
        p.device = (uint8_t)i;
        p.flags = (uint8_t)(i & QF_WIRE_F_KNOWN);
        p.status = (uint8_t)(i * 7);
        p.seq = bits[0] ^ (uint32_t)i;
        p.t_ns = i < 6 ? times[i] : (int64_t)(tu_rand(&rng) * 9.0e18) - 4500000000000000000LL;
        uint8_t b[QF_WIRE_FRAME_SIZE];
        assert_int_equal(qf_wire_encode(&p, b, sizeof b), QF_WIRE_OK);
        assert_int_equal(qf_wire_decode(b, sizeof b, &d), QF_WIRE_OK);
        assert_true(same_pose(&p, &d));
    }
}

static void test_frame_rejects(void **state)
{
    qf_wire_pose p = sample_pose(3, 77), d;
    uint8_t b[QF_WIRE_FRAME_SIZE + 1];
    assert_int_equal(qf_wire_encode(&p, b, QF_WIRE_FRAME_SIZE - 1), QF_WIRE_ERR_SHORT);
    assert_int_equal(qf_wire_encode(NULL, b, sizeof b), QF_WIRE_ERR_NULL);
    p.flags |= 0x80;
    assert_int_equal(qf_wire_encode(&p, b, sizeof b), QF_WIRE_ERR_FLAGS);
    p.flags &= QF_WIRE_F_KNOWN;
    assert_int_equal(qf_wire_encode(&p, b, sizeof b), QF_WIRE_OK);
    memset(&d, 0x5A, sizeof d);
    qf_wire_pose untouched = d;
    for (size_t n = 0; n < QF_WIRE_FRAME_SIZE; n++)
        assert_int_equal(qf_wire_decode(b, n, &d), QF_WIRE_ERR_SHORT);
    assert_int_equal(qf_wire_decode(b, QF_WIRE_FRAME_SIZE + 1, &d), QF_WIRE_ERR_LONG);
    /* every single-bit error is caught (CRC-32C: Hamming distance >= 6 here) */
    for (unsigned bit = 0; bit < QF_WIRE_FRAME_SIZE * 8; bit++) {
        b[bit / 8] ^= (uint8_t)(1u << (bit % 8));
        assert_int_equal(qf_wire_decode(b, QF_WIRE_FRAME_SIZE, &d), QF_WIRE_ERR_CRC);
        b[bit / 8] ^= (uint8_t)(1u << (bit % 8));
    }
    /* burst errors up to 32 bits are caught by any 32-bit CRC */
    for (unsigned start = 0; start + 4 <= QF_WIRE_FRAME_SIZE; start++) {
        b[start] ^= 0x81;
        b[start + 3] ^= 0x1;
        assert_int_equal(qf_wire_decode(b, QF_WIRE_FRAME_SIZE, &d), QF_WIRE_ERR_CRC);
        b[start] ^= 0x81;
        b[start + 3] ^= 0x1;
    }
    assert_memory_equal(&d, &untouched, sizeof d);
    /* a well-formed CRC over a wrong version / reserved flags */
    uint8_t v[QF_WIRE_FRAME_SIZE];
    memcpy(v, b, sizeof v);
    v[0] = 2;
    uint32_t c = qf_wire_crc32c(v, 44);
    v[44] = (uint8_t)c, v[45] = (uint8_t)(c >> 8), v[46] = (uint8_t)(c >> 16),
    v[47] = (uint8_t)(c >> 24);
    assert_int_equal(qf_wire_decode(v, sizeof v, &d), QF_WIRE_ERR_VERSION);
    memcpy(v, b, sizeof v);
    v[2] |= 0x08;
    c = qf_wire_crc32c(v, 44);
    v[44] = (uint8_t)c, v[45] = (uint8_t)(c >> 8), v[46] = (uint8_t)(c >> 16),
    v[47] = (uint8_t)(c >> 24);
    assert_int_equal(qf_wire_decode(v, sizeof v, &d), QF_WIRE_ERR_FLAGS);
    assert_int_equal(qf_wire_decode(b, QF_WIRE_FRAME_SIZE, &d), QF_WIRE_OK);
    assert_true(same_pose(&p, &d));
}

static void test_sample_conversion(void **state)
{
    qf_wire_pose w = sample_pose(1, 2);
    qf_sample s;
    qf_wire_to_sample(&w, &s);
    assert_int_equal(s.flags, QF_SAMPLE_POSITION);
    assert_true(s.t_ns == w.t_ns && s.q.z == w.q.z && s.p.z == w.p.z);
    w.flags = 0;
    qf_wire_to_sample(&w, &s);
    assert_int_equal(s.flags, QF_SAMPLE_LOST);
    qf_pose out = {{1, 0, 0, 0}, {1, 2, 3}};
    qf_wire_from_output(&w, 9, 10, 11, &out, QF_WARMUP, 0);
    assert_int_equal(w.flags, QF_WIRE_F_FILTERED | QF_WIRE_F_VALID);
    assert_int_equal(w.status, QF_WARMUP);
    assert_true(w.p.x == 0.0f && w.q.w == 1.0f && w.seq == 10 && w.t_ns == 11 && w.device == 9);
    qf_wire_from_output(&w, 9, 10, 11, &out, QF_OK, 1);
    assert_true(w.p.z == 3.0f && (w.flags & QF_WIRE_F_POSITION));
}

/* The run id rides in a tracker frame's status byte: every value survives
 * the frame and the CAN fragments; a filtered frame's status is never one. */
static void test_run_id(void **state)
{
    for (unsigned run = 0; run <= 255; run++) {
        qf_wire_pose w = sample_pose(3, 40 + run), d, c;
        w.flags = QF_WIRE_F_VALID;
        w.status = (uint8_t)run;
        uint8_t b[QF_WIRE_FRAME_SIZE];
        assert_int_equal(qf_wire_encode(&w, b, sizeof b), QF_WIRE_OK);
        assert_int_equal(b[3], run);
        assert_int_equal(qf_wire_decode(b, sizeof b, &d), QF_WIRE_OK);
        assert_int_equal(qf_wire_run_id(&d), run);
        qf_can_frame f[QF_CAN_FRAGMENTS];
        qf_can_reasm r;
        qf_can_reasm_init(&r, QF_CAN_DEFAULT_BASE);
        size_t nf = qf_can_fragment(&w, QF_CAN_DEFAULT_BASE, f, QF_CAN_FRAGMENTS);
        assert_int_equal(nf, QF_CAN_FRAGMENTS);
        int got = 0;
        for (size_t k = 0; k < nf; k++)
            got += qf_can_reasm_push(&r, &f[k], &c);
        assert_int_equal(got, 1);
        assert_int_equal(qf_wire_run_id(&c), run);
        w.flags |= QF_WIRE_F_FILTERED; /* the same byte is a qf_status now */
        assert_int_equal(qf_wire_run_id(&w), QF_WIRE_RUN_NONE);
    }
}

/* ---- COBS -------------------------------------------------------------------- */
static void check_cobs(const uint8_t *raw, size_t n, const uint8_t *enc, size_t m)
{
    uint8_t out[600], back[600];
    assert_int_equal(qf_cobs_encode(raw, n, out, sizeof out), m);
    assert_memory_equal(out, enc, m);
    assert_int_equal(qf_cobs_decode(enc, m, back, sizeof back), (long)n);
    if (n) assert_memory_equal(back, raw, n);
    /* one byte less room than needed fails cleanly */
    assert_int_equal(qf_cobs_encode(raw, n, out, m - 1), 0);
}

static void test_cobs_vectors(void **state)
{
    /* the examples of Cheshire & Baker's paper / the Wikipedia table */
    check_cobs((const uint8_t *)"", 0, (const uint8_t[]){0x01}, 1);
    check_cobs((const uint8_t[]){0x00}, 1, (const uint8_t[]){0x01, 0x01}, 2);
    check_cobs((const uint8_t[]){0x00, 0x00}, 2, (const uint8_t[]){0x01, 0x01, 0x01}, 3);
    check_cobs((const uint8_t[]){0x00, 0x11, 0x00}, 3, (const uint8_t[]){0x01, 0x02, 0x11, 0x01},
               4);
    check_cobs((const uint8_t[]){0x11, 0x22, 0x00, 0x33}, 4,
               (const uint8_t[]){0x03, 0x11, 0x22, 0x02, 0x33}, 5);
    check_cobs((const uint8_t[]){0x11, 0x22, 0x33, 0x44}, 4,
               (const uint8_t[]){0x05, 0x11, 0x22, 0x33, 0x44}, 5);
    check_cobs((const uint8_t[]){0x11, 0x00, 0x00, 0x00}, 4,
               (const uint8_t[]){0x02, 0x11, 0x01, 0x01, 0x01}, 5);
    uint8_t raw[300], enc[300];
    /* 01..FE (254 bytes): one full block, no trailing code */
    for (int i = 0; i < 254; i++)
        raw[i] = (uint8_t)(i + 1);
    enc[0] = 0xFF;
    memcpy(enc + 1, raw, 254);
    check_cobs(raw, 254, enc, 255);
    /* 00 01..FE (255 bytes) */
    raw[0] = 0;
    for (int i = 1; i < 255; i++)
        raw[i] = (uint8_t)i;
    enc[0] = 0x01;
    enc[1] = 0xFF;
    memcpy(enc + 2, raw + 1, 254);
    check_cobs(raw, 255, enc, 256);
    /* 01..FF (255 bytes): full block then a block of one */
    for (int i = 0; i < 255; i++)
        raw[i] = (uint8_t)(i + 1);
    enc[0] = 0xFF;
    memcpy(enc + 1, raw, 254);
    enc[255] = 0x02;
    enc[256] = 0xFF;
    check_cobs(raw, 255, enc, 257);
    /* 02..FF 00 (255 bytes) */
    for (int i = 0; i < 254; i++)
        raw[i] = (uint8_t)(i + 2);
    raw[254] = 0;
    enc[0] = 0xFF;
    memcpy(enc + 1, raw, 254);
    enc[255] = 0x01;
    enc[256] = 0x01;
    check_cobs(raw, 255, enc, 257);
    /* 03..FF 00 01 (255 bytes) */
    for (int i = 0; i < 253; i++)
        raw[i] = (uint8_t)(i + 3);
    raw[253] = 0;
    raw[254] = 1;
    enc[0] = 0xFE;
    memcpy(enc + 1, raw, 253);
    enc[254] = 0x02;
    enc[255] = 0x01;
    check_cobs(raw, 255, enc, 256);
}

static void test_cobs_malformed(void **state)
{
    uint8_t out[16];
    assert_int_equal(qf_cobs_decode((const uint8_t[]){0x00}, 1, out, sizeof out), -1);
    assert_int_equal(qf_cobs_decode((const uint8_t[]){0x03, 0x11}, 2, out, sizeof out), -1);
    assert_int_equal(qf_cobs_decode((const uint8_t[]){0x03, 0x11, 0x00}, 3, out, sizeof out), -1);
    assert_int_equal(qf_cobs_decode((const uint8_t[]){0x05, 1, 2, 3, 4}, 5, out, 3), -1);
    assert_int_equal(qf_cobs_decode((const uint8_t[]){0x01}, 1, out, 0), 0);
}

static void test_cobs_round_trip_random(void **state)
{
    uint64_t rng = 42;
    uint8_t raw[700], enc[720], back[700];
    for (int iter = 0; iter < 3000; iter++) {
        size_t n = (size_t)(tu_rand(&rng) * 700);
        double pz = tu_rand(&rng) < 0.3 ? 0.0 : tu_rand(&rng); /* some runs without zeros */
        for (size_t i = 0; i < n; i++)
            raw[i] = tu_rand(&rng) < pz ? 0 : (uint8_t)(1 + tu_rand(&rng) * 255);
        size_t m = qf_cobs_encode(raw, n, enc, sizeof enc);
        assert_true(m >= 1 && m <= n + QF_COBS_MAX_OVERHEAD(n) + (n == 0));
        assert_null(memchr(enc, 0, m));
        assert_int_equal(qf_cobs_decode(enc, m, back, sizeof back), (long)n);
        if (n) assert_memory_equal(raw, back, n);
    }
}

/* ---- stream decoder -------------------------------------------------------------- */
static size_t feed_all(qf_wire_stream *s, const uint8_t *d, size_t n, qf_wire_pose *got, size_t cap,
                       size_t chunk)
{
    size_t k = 0;
    for (size_t off = 0; off < n;) {
        size_t len = n - off < chunk ? n - off : chunk, used;
        while (len) {
            qf_wire_pose p;
            int r = qf_wire_stream_feed(s, d + off, len, &used, &p);
            if (r) {
                assert_true(k < cap);
                got[k++] = p;
            }
            off += used;
            len -= used;
        }
    }
    return k;
}

static void test_stream_clean_and_chunked(void **state)
{
    uint8_t wire[20 * QF_WIRE_SERIAL_MAX + 2];
    size_t n = 0;
    wire[n++] = 0; /* leading delimiter and idle fill are ignored */
    for (uint32_t i = 0; i < 20; i++) {
        qf_wire_pose p = sample_pose((uint8_t)(i % 3), i);
        size_t m = qf_wire_encode_serial(&p, wire + n, sizeof wire - n);
        assert_true(m > QF_WIRE_FRAME_SIZE && m <= QF_WIRE_SERIAL_MAX);
        n += m;
        if (i == 5) wire[n++] = 0;
    }
    const size_t chunks[] = {1, 7, 50, sizeof wire};
    for (int c = 0; c < 4; c++) {
        qf_wire_stream s;
        qf_wire_pose got[32];
        qf_wire_stream_init(&s);
        size_t k = feed_all(&s, wire, n, got, 32, chunks[c]);
        assert_int_equal(k, 20);
        for (uint32_t i = 0; i < 20; i++) {
            qf_wire_pose p = sample_pose((uint8_t)(i % 3), i);
            assert_true(same_pose(&p, &got[i]));
        }
        assert_int_equal(s.stats.frames, 20);
        assert_int_equal(s.stats.resyncs, 0);
        assert_int_equal(s.stats.bytes, n);
    }
}

static void test_stream_damage_costs_one_frame(void **state)
{
    uint8_t frames[10][QF_WIRE_SERIAL_MAX];
    size_t len[10];
    for (uint32_t i = 0; i < 10; i++) {
        qf_wire_pose p = sample_pose(1, i);
        len[i] = qf_wire_encode_serial(&p, frames[i], sizeof frames[i]);
    }
    uint8_t wire[2000];
    size_t n = 0;
    const uint8_t garbage[] = {0x13, 0x37, 0xFF, 0x42};
    for (int i = 0; i < 10; i++) {
        if (i == 1) { /* a bit flip inside frame 1 */
            memcpy(wire + n, frames[i], len[i]);
            wire[n + 20] ^= 0x10;
            n += len[i];
        } else if (i == 3) { /* frame 3 loses a byte */
            memcpy(wire + n, frames[i], 10);
            memcpy(wire + n + 10, frames[i] + 11, len[i] - 11);
            n += len[i] - 1;
        } else if (i == 5) { /* garbage then a delimiter before frame 5 */
            memcpy(wire + n, garbage, sizeof garbage);
            n += sizeof garbage;
            wire[n++] = 0;
            memcpy(wire + n, frames[i], len[i]);
            n += len[i];
        } else if (i == 7) { /* frame 7 is cut short (sender reset) */
            memcpy(wire + n, frames[i], 30);
            n += 30;
            wire[n++] = 0;
        } else {
            memcpy(wire + n, frames[i], len[i]);
            n += len[i];
        }
    }
    qf_wire_stream s;
    qf_wire_pose got[16];
    qf_wire_stream_init(&s);
    size_t k = feed_all(&s, wire, n, got, 16, 13);
    const uint32_t expect[] = {0, 2, 4, 5, 6, 8, 9};
    assert_int_equal(k, 7);
    for (size_t i = 0; i < k; i++)
        assert_int_equal(got[i].seq, expect[i]);
    assert_int_equal(s.stats.resyncs, 4);
    assert_int_equal(s.stats.crc_errors + s.stats.length_errors + s.stats.cobs_errors +
                         s.stats.format_errors,
                     4);
    assert_true(s.stats.crc_errors >= 1);
}

static void test_stream_lost_delimiter_costs_two(void **state)
{
    uint8_t wire[4 * QF_WIRE_SERIAL_MAX];
    size_t n = 0;
    for (uint32_t i = 0; i < 4; i++) {
        qf_wire_pose p = sample_pose(2, i);
        n += qf_wire_encode_serial(&p, wire + n, sizeof wire - n);
        if (i == 1) n--; /* drop the delimiter after frame 1: frames 1 and 2 merge */
    }
    qf_wire_stream s;
    qf_wire_pose got[4];
    qf_wire_stream_init(&s);
    size_t k = feed_all(&s, wire, n, got, 4, sizeof wire);
    assert_int_equal(k, 2);
    assert_int_equal(got[0].seq, 0);
    assert_int_equal(got[1].seq, 3);
    assert_int_equal(s.stats.resyncs, 1);
    assert_int_equal(s.stats.oversize, 1); /* 98 decoded bytes > QF_WIRE_STREAM_MAX */
}

static void test_stream_oversize_and_long_runs(void **state)
{
    qf_wire_stream s;
    qf_wire_pose p;
    size_t used;
    uint8_t run[1000];
    memset(run, 0x55, sizeof run); /* 1000 non-zero bytes: several 254-byte blocks */
    qf_wire_stream_init(&s);
    assert_int_equal(qf_wire_stream_feed(&s, run, sizeof run, &used, &p), 0);
    assert_int_equal(used, sizeof run);
    uint8_t z = 0;
    assert_int_equal(qf_wire_stream_feed(&s, &z, 1, &used, &p), 0);
    assert_int_equal(s.stats.oversize, 1);
    assert_int_equal(s.stats.resyncs, 1);
    /* then a good frame decodes */
    uint8_t f[QF_WIRE_SERIAL_MAX];
    qf_wire_pose want = sample_pose(0, 1);
    size_t m = qf_wire_encode_serial(&want, f, sizeof f);
    assert_int_equal(qf_wire_stream_feed(&s, f, m, &used, &p), 1);
    assert_int_equal(used, m);
    assert_true(same_pose(&want, &p));
    /* a COBS-valid 254-byte run decodes to a wrong length, not a crash */
    uint8_t enc[300];
    size_t e = qf_cobs_encode(run, 254, enc, sizeof enc);
    assert_int_equal(e, 255);
    qf_wire_stream_init(&s);
    qf_wire_stream_feed(&s, enc, e, &used, &p);
    qf_wire_stream_feed(&s, &z, 1, &used, &p);
    assert_int_equal(s.stats.oversize, 1);
    /* a short COBS-valid frame is a length error */
    e = qf_cobs_encode(run, 10, enc, sizeof enc);
    enc[e] = 0;
    qf_wire_stream_init(&s);
    assert_int_equal(qf_wire_stream_feed(&s, enc, e + 1, &used, &p), 0);
    assert_int_equal(s.stats.length_errors, 1);
    /* a block promising more bytes than arrive before the delimiter */
    const uint8_t cut[] = {0x10, 1, 2, 0};
    qf_wire_stream_init(&s);
    qf_wire_stream_feed(&s, cut, sizeof cut, &used, &p);
    assert_int_equal(s.stats.cobs_errors, 1);
}

/* ---- CAN ---------------------------------------------------------------------- */
static void test_can_fragment_round_trip(void **state)
{
    qf_wire_pose p = sample_pose(0x42, 0x1234), d;
    qf_can_frame f[QF_CAN_FRAGMENTS];
    assert_int_equal(qf_can_fragment(&p, QF_CAN_DEFAULT_BASE, f, 5), 0);
    assert_int_equal(qf_can_fragment(&p, QF_CAN_DEFAULT_BASE, f, QF_CAN_FRAGMENTS), 6);
    for (unsigned k = 0; k < 6; k++) {
        assert_int_equal(f[k].id, (0x0F5u << 19) | (0x42u << 11) | (0x34u << 3) | k);
        assert_int_equal(f[k].len, 8);
        assert_true(f[k].id <= QF_CAN_ID_MASK);
    }
    qf_can_reasm r;
    assert_int_equal(qf_can_reasm_init(&r, QF_CAN_DEFAULT_BASE), QF_WIRE_OK);
    /* any order within the pose */
    const int order[] = {3, 0, 5, 1, 4, 2};
    for (int i = 0; i < 6; i++) {
        int got = qf_can_reasm_push(&r, &f[order[i]], &d);
        assert_int_equal(got, i == 5);
    }
    assert_true(same_pose(&p, &d));
    /* CAN FD: one frame */
    qf_can_frame fd;
    assert_int_equal(qf_can_encode_fd(&p, QF_CAN_DEFAULT_BASE, &fd), QF_WIRE_OK);
    assert_int_equal(fd.len, 48);
    assert_int_equal(fd.id & 7u, QF_CAN_FD_WHOLE);
    memset(&d, 0, sizeof d);
    assert_int_equal(qf_can_reasm_push(&r, &fd, &d), 1);
    assert_true(same_pose(&p, &d));
    assert_int_equal(r.stats.poses, 2);
}

static void test_can_interleaved_and_lost(void **state)
{
    qf_can_reasm r;
    qf_can_reasm_init(&r, QF_CAN_DEFAULT_BASE);
    qf_can_frame f[3][QF_CAN_FRAGMENTS];
    for (int dev = 0; dev < 3; dev++) {
        qf_wire_pose p = sample_pose((uint8_t)dev, 10);
        qf_can_fragment(&p, QF_CAN_DEFAULT_BASE, f[dev], QF_CAN_FRAGMENTS);
    }
    qf_wire_pose d;
    int poses = 0;
    for (int k = 0; k < 6; k++) /* devices interleaved fragment by fragment */
        for (int dev = 0; dev < 3; dev++) {
            if (dev == 1 && k == 4) continue; /* device 1 loses fragment 4 */
            if (qf_can_reasm_push(&r, &f[dev][k], &d)) {
                poses++;
                assert_int_equal(d.seq, 10);
                assert_true(d.device != 1);
            }
        }
    assert_int_equal(poses, 2);
    /* the next pose of device 1 drops the half-assembled one and completes */
    qf_wire_pose p = sample_pose(1, 11);
    qf_can_frame g[QF_CAN_FRAGMENTS];
    qf_can_fragment(&p, QF_CAN_DEFAULT_BASE, g, QF_CAN_FRAGMENTS);
    for (int k = 0; k < 6; k++)
        assert_int_equal(qf_can_reasm_push(&r, &g[k], &d), k == 5);
    assert_true(same_pose(&p, &d));
    assert_int_equal(r.stats.abandoned, 1);
    /* the late fragment 4 of seq 10 now starts a slot that never completes */
    assert_int_equal(qf_can_reasm_push(&r, &f[1][4], &d), 0);
    assert_int_equal(r.stats.poses, 3);
}

static void test_can_bad_frames(void **state)
{
    qf_can_reasm r;
    qf_can_reasm_init(&r, QF_CAN_DEFAULT_BASE);
    assert_int_equal(qf_can_reasm_init(&r, 0x400), QF_WIRE_ERR_LONG);
    qf_can_reasm_init(&r, QF_CAN_DEFAULT_BASE);
    qf_wire_pose p = sample_pose(5, 1), d;
    qf_can_frame f[QF_CAN_FRAGMENTS];
    qf_can_fragment(&p, QF_CAN_DEFAULT_BASE, f, QF_CAN_FRAGMENTS);
    qf_can_frame other = f[0];
    other.id = qf_can_id(0x100, 5, 1, 0);
    assert_int_equal(qf_can_reasm_push(&r, &other, &d), 0);
    assert_int_equal(r.stats.foreign, 1);
    qf_can_frame bad = f[0];
    bad.len = 7;
    assert_int_equal(qf_can_reasm_push(&r, &bad, &d), 0);
    bad = f[0];
    bad.id = (bad.id & ~7u) | 6u;
    assert_int_equal(qf_can_reasm_push(&r, &bad, &d), 0);
    bad.id = (bad.id & ~7u) | QF_CAN_FD_WHOLE; /* whole-frame index in a classic frame */
    assert_int_equal(qf_can_reasm_push(&r, &bad, &d), 0);
    assert_int_equal(r.stats.malformed, 3);
    /* a corrupted fragment: assembled, CRC fails, nothing emitted */
    f[2].data[3] ^= 1;
    for (int k = 0; k < 6; k++)
        assert_int_equal(qf_can_reasm_push(&r, &f[k], &d), 0);
    assert_int_equal(r.stats.crc_errors, 1);
    /* a fragment of another device's frame under this device's id */
    qf_wire_pose q = sample_pose(6, 1);
    qf_can_frame g[QF_CAN_FRAGMENTS];
    qf_can_fragment(&q, QF_CAN_DEFAULT_BASE, g, QF_CAN_FRAGMENTS);
    for (int k = 0; k < 6; k++)
        g[k].id = qf_can_id(QF_CAN_DEFAULT_BASE, 5, 1, (unsigned)k);
    for (int k = 0; k < 6; k++)
        assert_int_equal(qf_can_reasm_push(&r, &g[k], &d), 0);
    assert_int_equal(r.stats.mismatches, 1);
    /* duplicates are tolerated */
    f[2].data[3] ^= 1;
    for (int k = 0; k < 6; k++) {
        assert_int_equal(qf_can_reasm_push(&r, &f[k], &d), k == 5);
        if (k == 1) assert_int_equal(qf_can_reasm_push(&r, &f[k], &d), 0);
    }
    assert_int_equal(r.stats.duplicates, 1);
}

static void test_can_more_devices_than_slots(void **state)
{
    qf_can_reasm r;
    qf_can_reasm_init(&r, QF_CAN_DEFAULT_BASE);
    qf_wire_pose d;
    /* QF_CAN_SLOTS + 4 devices each send their first fragment, then all the
     * rest: the four least recently touched partial poses are evicted. */
    enum { N = QF_CAN_SLOTS + 4 };
    qf_can_frame f[N][QF_CAN_FRAGMENTS];
    for (int dev = 0; dev < N; dev++) {
        qf_wire_pose p = sample_pose((uint8_t)dev, 3);
        qf_can_fragment(&p, QF_CAN_DEFAULT_BASE, f[dev], QF_CAN_FRAGMENTS);
    }
    for (int dev = 0; dev < N; dev++)
        assert_int_equal(qf_can_reasm_push(&r, &f[dev][0], &d), 0);
    assert_int_equal(r.stats.evictions, 4);
    /* the 16 devices still held complete; the evicted ones never do */
    int poses = 0;
    for (int dev = 4; dev < N; dev++)
        for (int k = 1; k < 6; k++)
            if (qf_can_reasm_push(&r, &f[dev][k], &d)) {
                poses++;
                assert_int_equal(d.device, dev);
                assert_int_equal(k, 5);
            }
    assert_int_equal(poses, QF_CAN_SLOTS);
    for (int k = 1; k < 6; k++)
        assert_int_equal(qf_can_reasm_push(&r, &f[0][k], &d), 0);
    assert_int_equal(r.stats.poses, QF_CAN_SLOTS);
    assert_int_equal(r.stats.evictions, 4);
}

static qf_usb_rx usb_rx; /* large: static */

/* Frames split across transfers of every size, ZLPs between them: the
 * same poses come out; a ZLP is counted, never an end of stream. */
static void test_usb_rx_transfers_and_zlps(void **state)
{
    uint8_t stream[3 * QF_WIRE_SERIAL_MAX];
    size_t len = 0;
    for (uint32_t k = 0; k < 3; k++) {
        qf_wire_pose p = sample_pose((uint8_t)k, 40 + k);
        len += qf_wire_encode_serial(&p, stream + len, sizeof stream - len);
    }
    for (size_t cut = 1; cut <= len; cut++) {
        qf_usb_rx_init(&usb_rx);
        uint32_t got = 0;
        for (size_t pos = 0; pos < len; pos += cut) {
            size_t n = len - pos < cut ? len - pos : cut;
            assert_int_equal(qf_usb_rx_transfer(&usb_rx, stream + pos, n), n);
            assert_int_equal(qf_usb_rx_transfer(&usb_rx, NULL, 0), 0); /* a ZLP */
            qf_wire_pose p;
            while (qf_usb_rx_next(&usb_rx, &p)) {
                qf_wire_pose want = sample_pose((uint8_t)got, 40 + got);
                assert_int_equal(p.device, want.device);
                assert_int_equal(p.seq, want.seq);
                assert_true(p.t_ns == want.t_ns);
                got++;
            }
        }
        assert_int_equal(got, 3);
        assert_int_equal(usb_rx.stats.zlps, (len + cut - 1) / cut);
        assert_int_equal(usb_rx.stats.bytes, len);
    }
}

/* A full queue drops what does not fit (counted); after a restart the
 * stream resynchronises at the next delimiter and the counters are kept. */
static void test_usb_rx_overrun_and_restart(void **state)
{
    static uint8_t big[QF_USB_RX_BUF + 100];
    memset(big, 0x55, sizeof big);
    qf_usb_rx_init(&usb_rx);
    assert_int_equal(qf_usb_rx_transfer(&usb_rx, big, sizeof big), QF_USB_RX_BUF);
    assert_int_equal(usb_rx.stats.overruns, 100);
    qf_wire_pose p;
    assert_int_equal(qf_usb_rx_next(&usb_rx, &p), 0); /* no delimiter: nothing */
    qf_usb_rx_restart(&usb_rx);
    assert_int_equal(usb_rx.stats.overruns, 100);
    uint8_t frame[QF_WIRE_SERIAL_MAX];
    qf_wire_pose want = sample_pose(9, 77);
    size_t n = qf_wire_encode_serial(&want, frame, sizeof frame);
    qf_usb_rx_transfer(&usb_rx, big, 10); /* the tail of a frame cut by the unplug */
    qf_usb_rx_transfer(&usb_rx, frame, n);
    assert_int_equal(qf_usb_rx_next(&usb_rx, &p), 0); /* merged with the junk: dropped */
    qf_usb_rx_transfer(&usb_rx, frame, n);
    assert_int_equal(qf_usb_rx_next(&usb_rx, &p), 1);
    assert_int_equal(p.seq, 77);
}

/* The sender's length never needs a ZLP, at either packet size. */
static void test_usb_tx_length(void **state)
{
    assert_int_equal(qf_usb_tx_length(50, QF_USB_FS_PACKET), 50);
    assert_int_equal(qf_usb_tx_length(64, QF_USB_FS_PACKET), 65);
    assert_int_equal(qf_usb_tx_length(12800, QF_USB_FS_PACKET), 12801);
    for (size_t n = 1; n < 5000; n++) {
        size_t m = qf_usb_tx_length(n, QF_USB_FS_PACKET);
        assert_true(m == n || m == n + 1);
        assert_true(m % QF_USB_FS_PACKET != 0 && m % QF_USB_HS_PACKET != 0);
    }
}

/* ---- control frames (ctl.h, docs/wire-format.md "Control frames") ------------ */
static qf_ctl_frame sample_ctl(uint8_t len)
{
    qf_ctl_frame f;
    memset(&f, 0, sizeof f);
    f.device = 3;
    f.op = QF_CTL_OP_CONFIGURE;
    f.flags_status = QF_CTL_F_LAST;
    f.token = 0xBEEF;
    f.offset = 0x0102;
    f.len = len;
    for (uint8_t i = 0; i < len; i++)
        f.payload[i] = (uint8_t)('a' + i % 26);
    return f;
}

static void test_ctl_layout(void **state)
{
    qf_ctl_frame f = sample_ctl(4);
    uint8_t out[QF_CTL_MAX];
    assert_int_equal(qf_ctl_encode(&f, out, sizeof out), 16);
    /* the table of docs/wire-format.md, byte by byte */
    const uint8_t head[12] = {0xC1, 3, 1, 1, 0xEF, 0xBE, 0x02, 0x01, 'a', 'b', 'c', 'd'};
    assert_memory_equal(out, head, sizeof head);
    const uint32_t crc = qf_wire_crc32c(out, 12);
    assert_int_equal(out[12], crc & 0xFF);
    assert_int_equal(out[13], (crc >> 8) & 0xFF);
    assert_int_equal(out[14], (crc >> 16) & 0xFF);
    assert_int_equal(out[15], crc >> 24);
    assert_int_equal(QF_CTL_PAYLOAD_MAX, 52);
    assert_int_equal(QF_CTL_MAX, QF_WIRE_STREAM_MAX); /* the stream decoder keeps it whole */
    assert_true(QF_CTL_STATS_COUNT * 4 <= QF_CTL_PAYLOAD_MAX);
}

static void test_ctl_round_trip_and_limits(void **state)
{
    for (unsigned len = 0; len <= QF_CTL_PAYLOAD_MAX; len++) {
        qf_ctl_frame f = sample_ctl((uint8_t)len), g;
        uint8_t out[QF_CTL_MAX];
        size_t n = qf_ctl_encode(&f, out, sizeof out);
        assert_int_equal(n, QF_CTL_MIN + len);
        assert_int_equal(qf_ctl_encode(&f, out, n - 1), 0); /* cap one short */
        memset(&g, 0x5A, sizeof g);
        assert_int_equal(qf_ctl_decode(out, n, &g), QF_WIRE_OK);
        assert_int_equal(g.device, f.device);
        assert_int_equal(g.op, f.op);
        assert_int_equal(g.flags_status, f.flags_status);
        assert_int_equal(g.token, f.token);
        assert_int_equal(g.offset, f.offset);
        assert_int_equal(g.len, len);
        assert_memory_equal(g.payload, f.payload, len);
        uint8_t ser[QF_CTL_MAX + 2];
        size_t m = qf_ctl_encode_serial(&f, ser, sizeof ser);
        assert_int_equal(m, n + 2); /* one code byte (no zeros here) and the delimiter */
        assert_int_equal(ser[m - 1], 0);
        assert_null(memchr(ser, 0, m - 1));
    }
    qf_ctl_frame big = sample_ctl(0);
    big.len = QF_CTL_PAYLOAD_MAX + 1;
    uint8_t out[2 * QF_CTL_MAX];
    assert_int_equal(qf_ctl_encode(&big, out, sizeof out), 0);
    assert_int_equal(qf_ctl_encode(NULL, out, sizeof out), 0);
}

static void test_ctl_rejects(void **state)
{
    qf_ctl_frame f = sample_ctl(10), g, before;
    uint8_t out[QF_CTL_MAX + 8];
    size_t n = qf_ctl_encode(&f, out, sizeof out);
    memset(&g, 0x5A, sizeof g);
    before = g;
    assert_int_equal(qf_ctl_decode(out, QF_CTL_MIN - 1, &g), QF_WIRE_ERR_SHORT);
    assert_int_equal(qf_ctl_decode(out, QF_CTL_MAX + 1, &g), QF_WIRE_ERR_LONG);
    for (size_t i = 0; i < n; i++) /* every single-bit error is caught */
        for (int bit = 0; bit < 8; bit++) {
            out[i] ^= (uint8_t)(1u << bit);
            assert_int_equal(qf_ctl_decode(out, n, &g), QF_WIRE_ERR_CRC);
            out[i] ^= (uint8_t)(1u << bit);
        }
    /* another type byte with a good CRC: not a control frame */
    out[0] = 0xC2;
    qf_ctl_put_u32(out + n - 4, qf_wire_crc32c(out, n - 4));
    assert_int_equal(qf_ctl_decode(out, n, &g), QF_WIRE_ERR_VERSION);
    assert_memory_equal(&g, &before, sizeof g); /* untouched on every error */
    assert_int_equal(qf_ctl_decode(NULL, n, &g), QF_WIRE_ERR_NULL);
}

/* Poses and control frames on one stream: feed_any tells them apart; a
 * receiver that knows only poses (qf_wire_stream_feed) drops the control
 * frames as length or format errors and loses no pose. */
static void test_ctl_mixed_stream(void **state)
{
    uint8_t wire[6 * QF_WIRE_SERIAL_MAX + 4 * (QF_CTL_MAX + 2) + 1];
    size_t n = 0;
    wire[n++] = 0;
    const uint8_t ctl_len[2] = {0, 36}; /* 12 bytes, and 48: a pose frame's length */
    for (uint32_t i = 0; i < 6; i++) {
        qf_wire_pose p = sample_pose((uint8_t)(i % 2), i);
        n += qf_wire_encode_serial(&p, wire + n, sizeof wire - n);
        if (i == 1 || i == 4) {
            qf_ctl_frame c = sample_ctl(ctl_len[i == 4]);
            c.op = QF_CTL_OP_STATS;
            n += qf_ctl_encode_serial(&c, wire + n, sizeof wire - n);
        }
    }
    const size_t chunks[] = {1, 13, sizeof wire};
    for (int k = 0; k < 3; k++) {
        qf_wire_stream s;
        qf_wire_stream_init(&s);
        unsigned poses = 0, controls = 0;
        for (size_t off = 0; off < n;) {
            size_t len = n - off < chunks[k] ? n - off : chunks[k], used = 0;
            qf_wire_pose p;
            qf_ctl_frame c;
            qf_wire_kind kind = qf_wire_stream_feed_any(&s, wire + off, len, &used, &p, &c);
            assert_true(used > 0 && used <= len);
            off += used;
            if (kind == QF_WIRE_POSE) {
                qf_wire_pose want = sample_pose((uint8_t)(poses % 2), poses);
                assert_true(same_pose(&p, &want));
                poses++;
            } else if (kind == QF_WIRE_CONTROL) {
                assert_int_equal(c.op, QF_CTL_OP_STATS);
                assert_int_equal(c.len, ctl_len[controls]);
                assert_int_equal(poses, controls == 0 ? 2 : 5); /* in stream order */
                controls++;
            }
        }
        assert_int_equal(poses, 6);
        assert_int_equal(controls, 2);
        assert_int_equal(s.stats.frames, 6);
        assert_int_equal(s.stats.controls, 2);
        assert_int_equal(s.stats.resyncs, 0);
        /* the pose-only receiver */
        qf_wire_stream old;
        qf_wire_pose got[8];
        qf_wire_stream_init(&old);
        assert_int_equal(feed_all(&old, wire, n, got, 8, chunks[k]), 6);
        assert_int_equal(old.stats.length_errors, 1); /* the 12-byte one */
        assert_int_equal(old.stats.format_errors, 1); /* 48 bytes, CRC good, byte 0 not 1 */
        assert_int_equal(old.stats.resyncs, 2);
        assert_int_equal(old.stats.controls, 0);
    }
    qf_wire_stream s;
    qf_wire_pose p;
    size_t used = 7;
    qf_wire_stream_init(&s);
    assert_int_equal(qf_wire_stream_feed_any(&s, wire, n, &used, &p, NULL), QF_WIRE_NONE);
    assert_int_equal(used, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crc_check_value),
        cmocka_unit_test(test_crc_alignments),
        cmocka_unit_test(test_frame_unaligned),
        cmocka_unit_test(test_frame_layout),
        cmocka_unit_test(test_frame_round_trip),
        cmocka_unit_test(test_frame_rejects),
        cmocka_unit_test(test_sample_conversion),
        cmocka_unit_test(test_run_id),
        cmocka_unit_test(test_cobs_vectors),
        cmocka_unit_test(test_cobs_malformed),
        cmocka_unit_test(test_cobs_round_trip_random),
        cmocka_unit_test(test_stream_clean_and_chunked),
        cmocka_unit_test(test_stream_damage_costs_one_frame),
        cmocka_unit_test(test_stream_lost_delimiter_costs_two),
        cmocka_unit_test(test_stream_oversize_and_long_runs),
        cmocka_unit_test(test_can_fragment_round_trip),
        cmocka_unit_test(test_can_interleaved_and_lost),
        cmocka_unit_test(test_can_bad_frames),
        cmocka_unit_test(test_can_more_devices_than_slots),
        cmocka_unit_test(test_usb_rx_transfers_and_zlps),
        cmocka_unit_test(test_usb_rx_overrun_and_restart),
        cmocka_unit_test(test_usb_tx_length),
        cmocka_unit_test(test_ctl_layout),
        cmocka_unit_test(test_ctl_round_trip_and_limits),
        cmocka_unit_test(test_ctl_rejects),
        cmocka_unit_test(test_ctl_mixed_stream),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
