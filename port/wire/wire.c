/* Pose frame codec and CRC-32C (layout in wire.h, rationale in
 * docs/wire-format.md). */
#include "wire.h"

#include <string.h>

QF_STATIC_ASSERT(sizeof(float) == 4, float_is_ieee_binary32);

/* CRC-32C, four bits at a time: a 16-entry table (64 bytes of flash) is the
 * trade-off between the bitwise loop (8 steps a byte) and the 1 KiB byte
 * table, which matters on the Cortex-M side that shares this code. */
static const uint32_t crc32c_nibble[16] = {0x00000000u, 0x105EC76Fu, 0x20BD8EDEu, 0x30E349B1u,
                                           0x417B1DBCu, 0x5125DAD3u, 0x61C69362u, 0x7198540Du,
                                           0x82F63B78u, 0x92A8FC17u, 0xA24BB5A6u, 0xB21572C9u,
                                           0xC38D26C4u, 0xD3D3E1ABu, 0xE330A81Au, 0xF36E6F75u};

uint32_t qf_wire_crc32c_update(uint32_t crc, const uint8_t *data, size_t n)
{
    uint32_t c = ~crc;
    if (!data) return crc;
    for (size_t i = 0; i < n; i++) {
        c ^= data[i];
        c = (c >> 4) ^ crc32c_nibble[c & 15u];
        c = (c >> 4) ^ crc32c_nibble[c & 15u];
    }
    return ~c;
}

uint32_t qf_wire_crc32c(const uint8_t *data, size_t n) { return qf_wire_crc32c_update(0, data, n); }

const char *qf_wire_result_str(qf_wire_result r)
{
    switch (r) {
    case QF_WIRE_OK:
        return "ok";
    case QF_WIRE_ERR_NULL:
        return "null";
    case QF_WIRE_ERR_SHORT:
        return "short";
    case QF_WIRE_ERR_LONG:
        return "long";
    case QF_WIRE_ERR_CRC:
        return "crc";
    case QF_WIRE_ERR_VERSION:
        return "version";
    case QF_WIRE_ERR_FLAGS:
        return "flags";
    case QF_WIRE_ERR_COBS:
        return "cobs";
    }
    return "unknown";
}

static void put_u32(uint8_t *o, uint32_t v)
{
    o[0] = (uint8_t)v;
    o[1] = (uint8_t)(v >> 8);
    o[2] = (uint8_t)(v >> 16);
    o[3] = (uint8_t)(v >> 24);
}

static uint32_t get_u32(const uint8_t *i)
{
    return (uint32_t)i[0] | (uint32_t)i[1] << 8 | (uint32_t)i[2] << 16 | (uint32_t)i[3] << 24;
}

static void put_f32(uint8_t *o, float f)
{
    uint32_t v;
    memcpy(&v, &f, sizeof v);
    put_u32(o, v);
}

static float get_f32(const uint8_t *i)
{
    uint32_t v = get_u32(i);
    float f;
    memcpy(&f, &v, sizeof f);
    return f;
}

qf_wire_result qf_wire_encode(const qf_wire_pose *pose, uint8_t *out, size_t cap)
{
    if (!pose || !out) return QF_WIRE_ERR_NULL;
    if (cap < QF_WIRE_FRAME_SIZE) return QF_WIRE_ERR_SHORT;
    if (pose->flags & ~QF_WIRE_F_KNOWN) return QF_WIRE_ERR_FLAGS;
    uint64_t t = (uint64_t)pose->t_ns; /* two's complement, defined for uint64_t */
    out[0] = (uint8_t)QF_WIRE_VERSION;
    out[1] = pose->device;
    out[2] = pose->flags;
    out[3] = pose->status;
    put_u32(out + 4, pose->seq);
    put_u32(out + 8, (uint32_t)t);
    put_u32(out + 12, (uint32_t)(t >> 32));
    put_f32(out + 16, pose->p.x);
    put_f32(out + 20, pose->p.y);
    put_f32(out + 24, pose->p.z);
    put_f32(out + 28, pose->q.w);
    put_f32(out + 32, pose->q.x);
    put_f32(out + 36, pose->q.y);
    put_f32(out + 40, pose->q.z);
    put_u32(out + QF_WIRE_CRC_OFFSET, qf_wire_crc32c(out, QF_WIRE_CRC_OFFSET));
    return QF_WIRE_OK;
}

qf_wire_result qf_wire_decode(const uint8_t *in, size_t n, qf_wire_pose *pose)
{
    if (!in || !pose) return QF_WIRE_ERR_NULL;
    if (n < QF_WIRE_FRAME_SIZE) return QF_WIRE_ERR_SHORT;
    if (n > QF_WIRE_FRAME_SIZE) return QF_WIRE_ERR_LONG;
    if (qf_wire_crc32c(in, QF_WIRE_CRC_OFFSET) != get_u32(in + QF_WIRE_CRC_OFFSET))
        return QF_WIRE_ERR_CRC;
    if (in[0] != QF_WIRE_VERSION) return QF_WIRE_ERR_VERSION;
    if (in[2] & ~QF_WIRE_F_KNOWN) return QF_WIRE_ERR_FLAGS;
    uint64_t t = (uint64_t)get_u32(in + 8) | (uint64_t)get_u32(in + 12) << 32;
    pose->device = in[1];
    pose->flags = in[2];
    pose->status = in[3];
    pose->seq = get_u32(in + 4);
    /* uint64 -> int64 without implementation-defined conversion */
    pose->t_ns = t <= (uint64_t)INT64_MAX ? (int64_t)t : -(int64_t)(~t) - 1;
    pose->p.x = get_f32(in + 16);
    pose->p.y = get_f32(in + 20);
    pose->p.z = get_f32(in + 24);
    pose->q.w = get_f32(in + 28);
    pose->q.x = get_f32(in + 32);
    pose->q.y = get_f32(in + 36);
    pose->q.z = get_f32(in + 40);
    return QF_WIRE_OK;
}

uint8_t qf_wire_run_id(const qf_wire_pose *w)
{
    return (w->flags & QF_WIRE_F_FILTERED) ? (uint8_t)QF_WIRE_RUN_NONE : w->status;
}

void qf_wire_to_sample(const qf_wire_pose *w, qf_sample *s)
{
    s->t_ns = w->t_ns;
    s->q = w->q;
    s->p = w->p;
    s->flags = 0;
    if (w->flags & QF_WIRE_F_POSITION) s->flags |= QF_SAMPLE_POSITION;
    if (!(w->flags & QF_WIRE_F_VALID)) s->flags |= QF_SAMPLE_LOST;
}

void qf_wire_from_output(qf_wire_pose *w, uint8_t device, uint32_t seq, int64_t t_ns,
                         const qf_pose *out, qf_status status, int with_position)
{
    w->device = device;
    w->flags = (uint8_t)(QF_WIRE_F_FILTERED | QF_WIRE_F_VALID);
    if (with_position) w->flags |= QF_WIRE_F_POSITION;
    w->status = (uint8_t)status;
    w->seq = seq;
    w->t_ns = t_ns;
    w->q = out->q;
    if (with_position) {
        w->p = out->p;
    } else {
        w->p.x = w->p.y = w->p.z = 0.0f;
    }
}
