/* SPDX-License-Identifier: MIT */
/* CAN fragmentation and reassembly of pose frames (can.h). */
#include "can.h"

#include <string.h>

#define ALL_FRAGMENTS ((uint8_t)((1u << QF_CAN_FRAGMENTS) - 1u))

uint32_t qf_can_id(uint16_t base, uint8_t device, uint32_t seq, unsigned fragment)
{
    return ((uint32_t)(base & QF_CAN_BASE_MAX) << 19) | ((uint32_t)device << 11) |
           ((seq & 0xFFu) << 3) | (fragment & 7u);
}

size_t qf_can_fragment(const qf_wire_pose *pose, uint16_t base, qf_can_frame *out, size_t cap)
{
    uint8_t frame[QF_WIRE_FRAME_SIZE];
    if (!out || cap < QF_CAN_FRAGMENTS || base > QF_CAN_BASE_MAX) return 0;
    if (qf_wire_encode(pose, frame, sizeof frame) != QF_WIRE_OK) return 0;
    for (unsigned k = 0; k < QF_CAN_FRAGMENTS; k++) {
        memset(&out[k], 0, sizeof out[k]);
        out[k].id = qf_can_id(base, pose->device, pose->seq, k);
        out[k].fd = 0;
        out[k].len = QF_CAN_FRAG_BYTES;
        memcpy(out[k].data, frame + (size_t)k * QF_CAN_FRAG_BYTES, QF_CAN_FRAG_BYTES);
    }
    return QF_CAN_FRAGMENTS;
}

qf_wire_result qf_can_encode_fd(const qf_wire_pose *pose, uint16_t base, qf_can_frame *out)
{
    if (!pose || !out) return QF_WIRE_ERR_NULL;
    if (base > QF_CAN_BASE_MAX) return QF_WIRE_ERR_LONG;
    memset(out, 0, sizeof *out);
    qf_wire_result r = qf_wire_encode(pose, out->data, sizeof out->data);
    if (r != QF_WIRE_OK) return r;
    out->id = qf_can_id(base, pose->device, pose->seq, QF_CAN_FD_WHOLE);
    out->fd = 1;
    out->len = QF_WIRE_FRAME_SIZE;
    return QF_WIRE_OK;
}

qf_wire_result qf_can_reasm_init(qf_can_reasm *r, uint16_t base)
{
    if (!r) return QF_WIRE_ERR_NULL;
    if (base > QF_CAN_BASE_MAX) return QF_WIRE_ERR_LONG;
    memset(r, 0, sizeof *r);
    r->base = base;
    return QF_WIRE_OK;
}

/* Decode an assembled frame and check it against its identifier. */
static int finish(qf_can_reasm *r, const uint8_t *buf, uint8_t device, uint8_t seq8,
                  qf_wire_pose *pose)
{
    qf_wire_pose p;
    qf_wire_result res = qf_wire_decode(buf, QF_WIRE_FRAME_SIZE, &p);
    if (res == QF_WIRE_ERR_CRC) {
        r->stats.crc_errors++;
        return 0;
    }
    if (res != QF_WIRE_OK || p.device != device || (uint8_t)(p.seq & 0xFFu) != seq8) {
        r->stats.mismatches++;
        return 0;
    }
    *pose = p;
    r->stats.poses++;
    return 1;
}

/* The device's slot, else a free one, else the least recently used one
 * (whose partial pose is abandoned). */
static qf_can_slot *slot_for(qf_can_reasm *r, uint8_t device)
{
    qf_can_slot *free_slot = NULL, *oldest = &r->slot[0];
    for (int i = 0; i < QF_CAN_SLOTS; i++) {
        qf_can_slot *s = &r->slot[i];
        if (s->used && s->device == device) return s;
        if (!s->used && !free_slot) free_slot = s;
        if (s->used && (uint32_t)(r->clock - s->touched) > (uint32_t)(r->clock - oldest->touched))
            oldest = s;
    }
    if (free_slot) return free_slot;
    r->stats.abandoned++;
    r->stats.evictions++;
    oldest->used = 0;
    return oldest;
}

int qf_can_reasm_push(qf_can_reasm *r, const qf_can_frame *f, qf_wire_pose *pose)
{
    if (!r || !f || !pose) return 0;
    r->stats.frames++;
    r->clock++;
    if (f->id > QF_CAN_ID_MASK || (f->id >> 19) != r->base) {
        r->stats.foreign++;
        return 0;
    }
    uint8_t device = (uint8_t)(f->id >> 11);
    uint8_t seq8 = (uint8_t)(f->id >> 3);
    unsigned k = f->id & 7u;
    if (k == QF_CAN_FD_WHOLE) {
        if (!f->fd || f->len != QF_WIRE_FRAME_SIZE) {
            r->stats.malformed++;
            return 0;
        }
        return finish(r, f->data, device, seq8, pose);
    }
    if (k >= QF_CAN_FRAGMENTS || f->len != QF_CAN_FRAG_BYTES) {
        r->stats.malformed++;
        return 0;
    }
    qf_can_slot *s = slot_for(r, device);
    if (s->used && s->seq8 != seq8) { /* a newer pose started: the old one is lost */
        r->stats.abandoned++;
        s->used = 0;
    }
    if (!s->used) {
        s->used = 1;
        s->device = device;
        s->seq8 = seq8;
        s->mask = 0;
    }
    s->touched = r->clock;
    uint8_t bit = (uint8_t)(1u << k);
    if (s->mask & bit) r->stats.duplicates++; /* keep the newest copy */
    s->mask |= bit;
    memcpy(s->buf + (size_t)k * QF_CAN_FRAG_BYTES, f->data, QF_CAN_FRAG_BYTES);
    if (s->mask != ALL_FRAGMENTS) return 0;
    s->used = 0;
    return finish(r, s->buf, device, seq8, pose);
}
