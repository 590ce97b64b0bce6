/* SPDX-License-Identifier: MIT */
/*
 * The device side of the USB mapping (docs/wire-format.md, "USB") through
 * Linux FunctionFS, for qf-tracker-sim --out usbgadget:FFS_DIR: a vendor
 * interface (class 0xFF) with bulk IN 0x81 and bulk OUT 0x02, 64-byte
 * packets at full speed and 512 at high speed. qfg_open() writes the
 * descriptors and strings to FFS_DIR/ep0 (the function is then ready for
 * the gadget's UDC to be bound), qfg_write() sends bytes on bulk IN once the
 * host has enabled the configuration, and resends them when the host went
 * away mid-transfer (so an unplug costs nothing; the receiver resynchronises
 * at a delimiter and drops a duplicate by its sequence number).
 */
#ifndef QF_POSIX_FFS_GADGET_H
#define QF_POSIX_FFS_GADGET_H

#define QFG_TRANSFER_MAX 16384 /* longest bulk IN transfer qfg_write sends */

#include <signal.h>
#include <stddef.h>
#include <stdint.h>

typedef struct qfg_gadget {
    char dir[400];
    int ep0, ep_in, ep_out;
    int enabled; /* the host configured us: bulk IN can be written */
    int pad;     /* 1 (default): avoid transfers needing a ZLP; 0 only to show why */
    uint64_t events, enables, disables, setups, resent, padded;
    uint8_t buf[QFG_TRANSFER_MAX + 2];
    char err[512];
} qfg_gadget;

/* 0, or -1 with g->err set. */
int qfg_open(qfg_gadget *g, const char *dir);
void qfg_close(qfg_gadget *g);
/* Handle ep0 events, waiting up to timeout_ms for the first (0: none). */
int qfg_events(qfg_gadget *g, int timeout_ms);
/* Send n bytes (a whole number of frames) as one bulk IN transfer, never
 * an exact multiple of the packet size (port/wire/usb.h); waits for the
 * host while it is away. 0 sent, -1 error or *stop set. */
int qfg_write(qfg_gadget *g, const uint8_t *data, size_t n, volatile sig_atomic_t *stop);

#endif
