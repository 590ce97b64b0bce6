/* SPDX-License-Identifier: MIT */
/*
 * CAN mapping of the pose frame (docs/wire-format.md, "CAN"): pure functions,
 * the SocketCAN link comes later.
 *
 * 29-bit extended identifier:
 *   bits 28..19  base (10 bits, configurable; tells qfilter traffic apart)
 *   bits 18..11  device id
 *   bits 10..3   sequence number, low 8 bits
 *   bits  2..0   fragment index: 0..5 classic CAN, 7 = whole frame (CAN FD)
 * Classic CAN: the 48-byte frame in 6 fragments of exactly 8 bytes, fragment
 * k carrying bytes [8k, 8k+8). CAN FD: one 48-byte frame (a valid FD length)
 * with fragment index 7. The frame's own CRC-32C and its device/sequence
 * fields check the reassembly.
 */
#ifndef QF_WIRE_CAN_H
#define QF_WIRE_CAN_H

#include "wire.h"

#ifdef __cplusplus
extern "C" {
#endif

#define QF_CAN_FRAGMENTS    6u /* classic fragments per pose */
#define QF_CAN_FRAG_BYTES   8u /* payload of each */
#define QF_CAN_FD_WHOLE     7u /* fragment index of a whole-pose FD frame */
#define QF_CAN_BASE_MAX     0x3FFu
#define QF_CAN_ID_MASK      0x1FFFFFFFu
#define QF_CAN_DEFAULT_BASE 0x0F5u
#ifndef QF_CAN_SLOTS
#define QF_CAN_SLOTS 16 /* devices being reassembled at once */
#endif

typedef struct qf_can_frame {
    uint32_t id;      /* 29-bit extended identifier */
    uint8_t fd;       /* 1: CAN FD frame */
    uint8_t len;      /* payload bytes: 8 (classic) or 48 (FD) */
    uint8_t data[64]; /* payload */
} qf_can_frame;

/* Identifier of a fragment; fields are masked to their widths. */
uint32_t qf_can_id(uint16_t base, uint8_t device, uint32_t seq, unsigned fragment);

/* Classic CAN: write QF_CAN_FRAGMENTS frames to out (room for cap frames).
 * Returns the number of frames, 0 on error (bad flags, cap, base). */
size_t qf_can_fragment(const qf_wire_pose *pose, uint16_t base, qf_can_frame *out, size_t cap);
/* CAN FD: the whole pose in one frame. */
qf_wire_result qf_can_encode_fd(const qf_wire_pose *pose, uint16_t base, qf_can_frame *out);

typedef struct qf_can_stats {
    uint64_t frames;     /* CAN frames pushed */
    uint64_t poses;      /* complete poses emitted */
    uint64_t foreign;    /* other base, not extended-sized, ignored */
    uint64_t malformed;  /* ours but bad length/index/FD combination */
    uint64_t duplicates; /* fragment already held for this pose */
    uint64_t abandoned;  /* partial poses dropped (newer sequence or eviction) */
    uint64_t evictions;  /* of those, slot taken for another device */
    uint64_t crc_errors; /* assembled frame failed its CRC */
    uint64_t mismatches; /* frame decoded but device/sequence differ from the id,
                            or version/flags wrong */
} qf_can_stats;

typedef struct qf_can_slot {
    uint8_t used;
    uint8_t device;
    uint8_t seq8;
    uint8_t mask; /* bit k: fragment k held */
    uint32_t touched;
    uint8_t buf[QF_WIRE_FRAME_SIZE];
} qf_can_slot;

typedef struct qf_can_reasm {
    uint16_t base;
    uint32_t clock; /* push counter, for least-recently-used eviction */
    qf_can_slot slot[QF_CAN_SLOTS];
    qf_can_stats stats;
} qf_can_reasm;

/* QF_WIRE_ERR_LONG if base > QF_CAN_BASE_MAX. */
qf_wire_result qf_can_reasm_init(qf_can_reasm *r, uint16_t base);
/* Push one received frame. Returns 1 with *pose written when it completed
 * a pose that passed every check, else 0. A pose is emitted only whole:
 * fragments of different devices may interleave (one slot each); a
 * fragment with a newer sequence number for a device drops that device's
 * partial pose; fragments may arrive in any order within a pose. */
int qf_can_reasm_push(qf_can_reasm *r, const qf_can_frame *f, qf_wire_pose *pose);

#ifdef __cplusplus
}
#endif
#endif
