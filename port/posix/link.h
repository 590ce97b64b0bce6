/* SPDX-License-Identifier: MIT */
/*
 * Links of the host bridge: one interface over every transport, so the
 * bridge's event loop never knows which one it drives. A link moves whole
 * poses (qf_wire_pose); its framing lives inside it:
 *
 *   kind        spec                     framing in / out
 *   serial      serial:PATH[,BAUD]       COBS byte stream (termios raw, 8N1)
 *   udp         udp:HOST:PORT (out)      one COBS frame + 0x00 per datagram
 *               udp:[HOST:]PORT (in)     each datagram through the COBS stream
 *                                        decoder on its own (ends a frame)
 *   stdout      stdout                   out: qf-replay's CSV (pose_csv.h);
 *                                        raw COBS bytes with stdout:raw
 *   file        file:CAPTURE             in: capture reader (capture.h), one pose
 *                                        per device per record, seq = record index
 *
 *   can         can:IFACE[,fd][,base=N]  SocketCAN CAN_RAW, 29-bit ids of port/wire/can.h:
 *                                        out: 6 classic fragments, or one FD frame
 *                                        with ",fd"; in: classic and FD frames both
 *                                        (CAN_RAW_FD_FRAMES when the interface
 *                                        allows), reassembled by qf_can_reasm
 *   usb         usb:VID:PID (in)         libusb-1.0 (link_usb.c): the vendor
 *                                        interface's bulk IN endpoint carrying the
 *                                        COBS stream (docs/wire-format.md, "USB")
 *
 * Every kind supplies open/close, a pollable fd, read_pose and write_pose;
 * the down/retry life cycle below is common. CAN error frames (bus errors,
 * controller problems, bus-off) are received and counted, never fatal; an
 * interface that is down (ENETDOWN) is counted and waited out; one that
 * vanished (ENODEV) takes the link down and it is re-bound by name on retry.
 * A USB device that is unplugged (LIBUSB_ERROR_NO_DEVICE, a failed transfer)
 * takes the link down; each retry enumerates afresh, so the device is found
 * again when it is plugged back in, without a restart.
 *
 * Life cycle: qfl_open(); while up, qfl_read_pose()/qfl_write_pose(); when
 * either reports the link down (device unplugged, pty master closed, EIO),
 * the caller calls qfl_down() and later qfl_retry() until it is up again,
 * with exponential backoff from QFL_BACKOFF_MIN_NS to the link's
 * backoff_max_ns. Nothing here allocates.
 */
#ifndef QF_POSIX_LINK_H
#define QF_POSIX_LINK_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "can.h"
#include "capture.h"
#include "usb.h"
#include "wire.h"

#define QFL_BACKOFF_MIN_NS 20000000LL   /* 20 ms */
#define QFL_BACKOFF_MAX_NS 1000000000LL /* 1 s default cap */
#define QFL_OUT_BUF        16384        /* bytes queued for a slow serial port */
#define QFL_IN_BUF         4096

typedef enum { QFL_SERIAL, QFL_UDP, QFL_STDOUT, QFL_FILE, QFL_CAN, QFL_USB } qfl_kind;

typedef struct qfl_link_stats {
    uint64_t opens;         /* successful opens (1 + reconnects) */
    uint64_t open_failures; /* failed attempts */
    uint64_t downs;         /* times the link went away */
    uint64_t bytes_in, bytes_out;
    uint64_t dropped_out; /* output frames dropped (link down or full) */
    /* CAN */
    uint64_t can_frames_in, can_frames_out;
    uint64_t can_error_frames; /* error frames received (CAN_ERR_FLAG) */
    uint64_t can_bus_off;      /* of those, reporting bus-off */
    uint64_t can_net_down;     /* ENETDOWN: interface down, frames lost */
    /* USB */
    uint64_t usb_transfers, usb_zlps, usb_transfer_errors;
} qfl_link_stats;

struct qfl_usb; /* libusb state (link_usb.c) */

typedef struct qfl_link {
    qfl_kind kind;
    int output; /* 1: used for output */
    char path[512];
    char host[256];
    char port[16];
    int baud;
    int raw; /* stdout:raw */
    int fd;  /* -1 while down */
    int is_up;
    int64_t retry_at_ns, backoff_ns, backoff_max_ns;
    /* byte-stream input */
    qf_wire_stream stream;
    uint8_t in[QFL_IN_BUF];
    size_t in_len, in_pos;
    /* UDP input: each datagram is decoded on its own (a partial frame at its
     * end is finished there, never joined to the next datagram); src_key
     * names the sender (address and port) of the pose just read, 0 on other
     * links, so a new sender socket is seen (qf-bridge: restarts). */
    int dgram_open;
    uint64_t src_key;
    /* queued output bytes */
    uint8_t out[QFL_OUT_BUF];
    size_t out_len;
    /* file input */
    qfc_reader reader;
    qfc_record rec;
    int rec_next_dev; /* next device of rec to emit; rec.ndev when used up */
    uint32_t rec_index;
    /* CAN */
    int can_fd;        /* ",fd": send CAN FD frames */
    int can_fd_ok;     /* the socket takes CAN FD frames */
    uint16_t can_base; /* identifier base (can.h) */
    char iface[32];
    qf_can_reasm reasm;
    /* USB */
    uint16_t usb_vid, usb_pid;
    struct qfl_usb *usb;
    qf_usb_rx usb_rx;
    /* stdout CSV */
    FILE *csv;
    int csv_device; /* device printed (-1: all) */
    int csv_started, csv_has_p;
    qfl_link_stats stats;
    char err[640];
} qfl_link;

/* Parse a spec (table above) and check all of it: path, baud rate (one
 * the serial code can set), UDP port (1..65535) and host (IPv4/IPv6 literal
 * or a well-formed name), CAN interface name and options, USB VID:PID (1..4
 * hex digits each). Returns 0, or -1 with l->err set (one line): a bad spec
 * is found here, before anything opens, never retried. */
int qfl_parse(qfl_link *l, const char *spec, int output);
/* Open; 0 up, -1 failed (l->err says why; the caller may qfl_down()). */
int qfl_open(qfl_link *l);
void qfl_close(qfl_link *l);
/* fd to poll (POLLIN for input; POLLOUT while qfl_pending() for output),
 * -1 if none (down, or a file, which is always ready). */
int qfl_poll_fd(const qfl_link *l);
size_t qfl_pending(const qfl_link *l);
/* Next input pose: 1 got one, 0 none available now, -1 link down,
 * -2 end of input (file). */
int qfl_read_pose(qfl_link *l, qf_wire_pose *pose);
/* Queue and send one output pose: 0 sent or queued, 1 dropped (full or
 * down: counted), -1 link went down now. */
int qfl_write_pose(qfl_link *l, const qf_wire_pose *pose);
/* Push queued bytes: 0 ok, -1 link down. Also flushes CSV. */
int qfl_flush(qfl_link *l);
/* Mark down: close and schedule a retry with backoff. */
void qfl_down(qfl_link *l, int64_t now_ns);
/* If down and due, try to open. Returns 1 if up (was or is now). */
int qfl_retry(qfl_link *l, int64_t now_ns);
/* CAN: send one frame now. 0 sent, 1 would block (queue full: retry),
 * 2 lost (interface down, counted), -1 link down (l->err set). */
int qfl_can_send(qfl_link *l, const qf_can_frame *f);
/* CAN: an error frame (CAN_ERR_FLAG | class bits, 8 data bytes), as a
 * controller reports them; used by the simulator's bus-error fault. */
int qfl_can_send_error(qfl_link *l, uint32_t err_class);
/* The libusb link (link_usb.c), called through the functions above. Built
 * without libusb-1.0 (QF_HAVE_LIBUSB undefined), every open fails with a
 * message saying so. The pollable fd is an epoll set of libusb's fds. */
int qfl_usb_supported(void); /* 1 if built with libusb-1.0 (QF_HAVE_LIBUSB) */
int qfl_usb_open(qfl_link *l);
void qfl_usb_close(qfl_link *l);
int qfl_usb_read_pose(qfl_link *l, qf_wire_pose *pose);
/* CLOCK_MONOTONIC in ns. */
int64_t qfl_now_ns(void);

#endif
