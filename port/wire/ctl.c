/* SPDX-License-Identifier: MIT */
/* Control frame codec (ctl.h; layout and rules in docs/wire-format.md). */
#include "ctl.h"

#include <string.h>

void qf_ctl_put_u32(uint8_t *o, uint32_t v)
{
    o[0] = (uint8_t)v;
    o[1] = (uint8_t)(v >> 8);
    o[2] = (uint8_t)(v >> 16);
    o[3] = (uint8_t)(v >> 24);
}

uint32_t qf_ctl_get_u32(const uint8_t *i)
{
    return (uint32_t)i[0] | (uint32_t)i[1] << 8 | (uint32_t)i[2] << 16 | (uint32_t)i[3] << 24;
}

size_t qf_ctl_encode(const qf_ctl_frame *f, uint8_t *out, size_t cap)
{
    if (!f || !out || f->len > QF_CTL_PAYLOAD_MAX) return 0;
    const size_t n = QF_CTL_MIN + f->len;
    if (cap < n) return 0;
    out[0] = (uint8_t)QF_CTL_TYPE;
    out[1] = f->device;
    out[2] = f->op;
    out[3] = f->flags_status;
    out[4] = (uint8_t)f->token;
    out[5] = (uint8_t)(f->token >> 8);
    out[6] = (uint8_t)f->offset;
    out[7] = (uint8_t)(f->offset >> 8);
    if (f->len) memcpy(out + QF_CTL_HEADER, f->payload, f->len);
    qf_ctl_put_u32(out + n - 4u, qf_wire_crc32c(out, n - 4u));
    return n;
}

qf_wire_result qf_ctl_decode(const uint8_t *in, size_t n, qf_ctl_frame *f)
{
    if (!in || !f) return QF_WIRE_ERR_NULL;
    if (n < QF_CTL_MIN) return QF_WIRE_ERR_SHORT;
    if (n > QF_CTL_MAX) return QF_WIRE_ERR_LONG;
    if (qf_wire_crc32c(in, n - 4u) != qf_ctl_get_u32(in + n - 4u)) return QF_WIRE_ERR_CRC;
    if (in[0] != QF_CTL_TYPE) return QF_WIRE_ERR_VERSION;
    f->device = in[1];
    f->op = in[2];
    f->flags_status = in[3];
    f->token = (uint16_t)(in[4] | in[5] << 8);
    f->offset = (uint16_t)(in[6] | in[7] << 8);
    f->len = (uint8_t)(n - QF_CTL_MIN);
    if (f->len) memcpy(f->payload, in + QF_CTL_HEADER, f->len);
    return QF_WIRE_OK;
}

size_t qf_ctl_encode_serial(const qf_ctl_frame *f, uint8_t *out, size_t cap)
{
    uint8_t frame[QF_CTL_MAX];
    const size_t n = qf_ctl_encode(f, frame, sizeof frame);
    if (n == 0 || !out || cap < 2) return 0;
    const size_t m = qf_cobs_encode(frame, n, out, cap - 1);
    if (m == 0) return 0;
    out[m] = 0;
    return m + 1;
}
