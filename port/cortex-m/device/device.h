/* SPDX-License-Identifier: MIT */
/*
 * The device loop's compile-time sizes and its statistics (device.c). All
 * storage is static: QFD_MAX_DEVICES chains, the two rings, one stream
 * decoder, one settings buffer. Override the sizes with -D.
 */
#ifndef QFD_DEVICE_H
#define QFD_DEVICE_H

#include <stdint.h>

#include "ctl.h"

#ifndef QFD_MAX_DEVICES
#define QFD_MAX_DEVICES 4 /* device ids 0..QFD_MAX_DEVICES-1 get a chain */
#endif
#ifndef QFD_RX_RING
#define QFD_RX_RING 256u /* bytes, a power of two: five frames of 50 bytes */
#endif
#ifndef QFD_TX_RING
#define QFD_TX_RING 1024u /* bytes, a power of two: twenty answers */
#endif
#if (QFD_RX_RING & (QFD_RX_RING - 1u)) || (QFD_TX_RING & (QFD_TX_RING - 1u))
#error "QFD_RX_RING and QFD_TX_RING must be powers of two"
#endif

/* Start-up chain of each device id (settings text, qf_config_parse); the
 * host changes it at run time with a CONFIGURE control frame. */
#ifndef QFD_DEFAULT_SETTINGS
#define QFD_DEFAULT_SETTINGS                                                                       \
    {                                                                                              \
        "spfir kernel=1,4,6,4,1 predict=2 trace=5", "kalman model=cv process=0.001 measure=0.1",   \
            "des alpha=0.3 tau=1", "none"                                                          \
    }
#endif

/* Counters, u32 (they wrap), in the order of a STATS acknowledgement
 * (QF_CTL_STAT_*, port/wire/ctl.h). */
typedef struct qfd_stats {
    uint32_t v[QF_CTL_STATS_COUNT];
} qfd_stats;

#endif
