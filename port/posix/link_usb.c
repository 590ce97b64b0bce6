/* SPDX-License-Identifier: MIT */
/*
 * The libusb link of the bridge (link.h, kind QFL_USB): usb:VID:PID.
 *
 * The device's vendor-specific interface (class 0xFF) with a bulk IN
 * endpoint is claimed (0x81 in docs/wire-format.md; the address is read
 * from the descriptors, since a gadget's controller may assign another),
 * and USB_TRANSFERS bulk IN transfers are kept in flight so the device
 * never waits for the host between transfers. Each completed transfer is
 * queued whole in a qf_usb_rx (port/wire/usb.h), ZLPs included, and decoded
 * as the COBS stream; the loop's pollable fd is an epoll set holding
 * libusb's own fds (kept current by libusb's pollfd notifiers), and events
 * are handled without blocking when it is ready.
 *
 * Hot-plug: a transfer that completes with LIBUSB_TRANSFER_NO_DEVICE (or
 * cannot be resubmitted) takes the link down; the bridge's common retry
 * then opens it again with backoff. Each open starts a fresh libusb context,
 * so the device list is enumerated from sysfs on every attempt and a
 * re-plugged device is found even where no hot-plug events reach libusb
 * (Debian's libusb takes them from udevd, which a minimal system lacks).
 * libusb allocates (the context, the transfers); this link's own state is
 * one block allocated at open and freed at close.
 */
#include "link.h"

#ifndef QF_HAVE_LIBUSB

int qfl_usb_supported(void) { return 0; }

int qfl_usb_open(qfl_link *l)
{
    snprintf(l->err, sizeof l->err, "usb: qf-bridge was built without libusb-1.0");
    return -1;
}

void qfl_usb_close(qfl_link *l) { l->fd = -1; }

int qfl_usb_read_pose(qfl_link *l, qf_wire_pose *pose)
{
    (void)pose;
    snprintf(l->err, sizeof l->err, "usb: not available");
    return -1;
}

#else

int qfl_usb_supported(void) { return 1; }

#include <errno.h>
#include <libusb.h>
#include <poll.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/time.h>
#include <unistd.h>

#define USB_TRANSFERS      4
#define USB_TRANSFER_BYTES 2048 /* a multiple of both packet sizes */
#define USB_MAX_ERRORS     16   /* failed transfers in a row before giving up */

struct qfl_usb {
    libusb_context *ctx;
    libusb_device_handle *handle;
    int iface, claimed;
    unsigned char ep_in;
    struct libusb_transfer *xfer[USB_TRANSFERS];
    unsigned char buf[USB_TRANSFERS][USB_TRANSFER_BYTES];
    int in_flight, gone, errors_in_row, closing;
    qfl_link *link;
};

static uint32_t epoll_events(short ev)
{
    return (uint32_t)(((ev & POLLIN) ? EPOLLIN : 0) | ((ev & POLLOUT) ? EPOLLOUT : 0));
}

static void on_pollfd_added(int fd, short events, void *user)
{
    qfl_link *l = user;
    struct epoll_event e;
    memset(&e, 0, sizeof e);
    e.events = epoll_events(events);
    e.data.fd = fd;
    if (epoll_ctl(l->fd, EPOLL_CTL_ADD, fd, &e) != 0 && errno == EEXIST)
        epoll_ctl(l->fd, EPOLL_CTL_MOD, fd, &e);
}

static void on_pollfd_removed(int fd, void *user)
{
    qfl_link *l = user;
    epoll_ctl(l->fd, EPOLL_CTL_DEL, fd, NULL);
}

static int usb_fail(qfl_link *l, const char *what, int code)
{
    snprintf(l->err, sizeof l->err, "usb %04x:%04x: %s%s%s", l->usb_vid, l->usb_pid, what,
             code ? ": " : "", code ? libusb_error_name(code) : "");
    return -1;
}

static void LIBUSB_CALL on_transfer(struct libusb_transfer *t)
{
    struct qfl_usb *u = t->user_data;
    qfl_link *l = u->link;
    u->in_flight--;
    switch (t->status) {
    case LIBUSB_TRANSFER_COMPLETED:
        qf_usb_rx_transfer(&l->usb_rx, t->buffer, (size_t)t->actual_length);
        l->stats.usb_transfers++;
        if (t->actual_length == 0) l->stats.usb_zlps++;
        l->stats.bytes_in += (uint64_t)t->actual_length;
        u->errors_in_row = 0;
        break;
    case LIBUSB_TRANSFER_CANCELLED:
        return;
    case LIBUSB_TRANSFER_NO_DEVICE:
        u->gone = 1;
        return;
    default: /* error, stall, overflow, timeout: count, try again */
        l->stats.usb_transfer_errors++;
        if (++u->errors_in_row > USB_MAX_ERRORS) {
            u->gone = 1;
            return;
        }
        if (t->status == LIBUSB_TRANSFER_STALL) libusb_clear_halt(u->handle, u->ep_in);
        break;
    }
    if (u->closing || u->gone) return;
    if (libusb_submit_transfer(t) == 0)
        u->in_flight++;
    else
        u->gone = 1; /* the device went away between completion and resubmission */
}

/* The first vendor-specific interface with a bulk IN endpoint. */
static int find_interface(struct qfl_usb *u)
{
    struct libusb_config_descriptor *cfg = NULL;
    int rc = libusb_get_active_config_descriptor(libusb_get_device(u->handle), &cfg);
    if (rc != 0) return rc;
    rc = LIBUSB_ERROR_NOT_FOUND;
    for (int i = 0; i < cfg->bNumInterfaces && rc != 0; i++) {
        for (int a = 0; a < cfg->interface[i].num_altsetting && rc != 0; a++) {
            const struct libusb_interface_descriptor *d = &cfg->interface[i].altsetting[a];
            if (d->bInterfaceClass != QF_USB_CLASS_VENDOR) continue;
            for (int e = 0; e < d->bNumEndpoints; e++) {
                const struct libusb_endpoint_descriptor *ep = &d->endpoint[e];
                if ((ep->bmAttributes & 3) == LIBUSB_TRANSFER_TYPE_BULK &&
                    (ep->bEndpointAddress & LIBUSB_ENDPOINT_IN)) {
                    u->iface = d->bInterfaceNumber;
                    u->ep_in = ep->bEndpointAddress;
                    rc = 0;
                    break;
                }
            }
        }
    }
    libusb_free_config_descriptor(cfg);
    return rc;
}

int qfl_usb_open(qfl_link *l)
{
    struct qfl_usb *u = calloc(1, sizeof *u);
    if (!u) return usb_fail(l, "out of memory", 0);
    u->link = l;
    l->usb = u;
    l->fd = epoll_create1(EPOLL_CLOEXEC);
    if (l->fd < 0) {
        qfl_usb_close(l);
        snprintf(l->err, sizeof l->err, "epoll: %s", strerror(errno));
        return -1;
    }
    int rc = libusb_init(&u->ctx);
    if (rc != 0) {
        u->ctx = NULL;
        qfl_usb_close(l);
        return usb_fail(l, "libusb_init", rc);
    }
    libusb_set_pollfd_notifiers(u->ctx, on_pollfd_added, on_pollfd_removed, l);
    const struct libusb_pollfd **fds = libusb_get_pollfds(u->ctx);
    for (int i = 0; fds && fds[i]; i++)
        on_pollfd_added(fds[i]->fd, fds[i]->events, l);
    libusb_free_pollfds(fds);

    u->handle = libusb_open_device_with_vid_pid(u->ctx, l->usb_vid, l->usb_pid);
    if (!u->handle) {
        qfl_usb_close(l);
        return usb_fail(l, "no such device (or no permission)", 0);
    }
    if ((rc = find_interface(u)) != 0) {
        qfl_usb_close(l);
        return usb_fail(l, "no vendor interface with a bulk IN endpoint", rc);
    }
    libusb_set_auto_detach_kernel_driver(u->handle, 1);
    if ((rc = libusb_claim_interface(u->handle, u->iface)) != 0) {
        qfl_usb_close(l);
        return usb_fail(l, "claim interface", rc);
    }
    u->claimed = 1;
    for (int i = 0; i < USB_TRANSFERS; i++) {
        u->xfer[i] = libusb_alloc_transfer(0);
        if (!u->xfer[i]) {
            qfl_usb_close(l);
            return usb_fail(l, "transfer", LIBUSB_ERROR_NO_MEM);
        }
        libusb_fill_bulk_transfer(u->xfer[i], u->handle, u->ep_in, u->buf[i], USB_TRANSFER_BYTES,
                                  on_transfer, u, 0);
        if ((rc = libusb_submit_transfer(u->xfer[i])) != 0) {
            qfl_usb_close(l);
            return usb_fail(l, "submit", rc);
        }
        u->in_flight++;
    }
    return 0;
}

void qfl_usb_close(qfl_link *l)
{
    struct qfl_usb *u = l->usb;
    if (u) {
        u->closing = 1;
        for (int i = 0; i < USB_TRANSFERS; i++)
            if (u->xfer[i]) libusb_cancel_transfer(u->xfer[i]);
        /* wait (bounded) for the cancellations, so no callback outlives u */
        for (int round = 0; u->in_flight > 0 && round < 50; round++) {
            struct timeval tv = {0, 20000};
            libusb_handle_events_timeout_completed(u->ctx, &tv, NULL);
        }
        int all_back = u->in_flight <= 0;
        for (int i = 0; i < USB_TRANSFERS && all_back; i++)
            libusb_free_transfer(u->xfer[i]);
        if (u->claimed) libusb_release_interface(u->handle, u->iface);
        if (u->handle) libusb_close(u->handle);
        if (u->ctx) {
            libusb_set_pollfd_notifiers(u->ctx, NULL, NULL, NULL);
            libusb_exit(u->ctx);
        }
        /* transfers that never came back are left to the exited context
         * rather than freed under a callback that may still run */
        if (all_back) free(u);
        l->usb = NULL;
    }
    if (l->fd >= 0) close(l->fd);
    l->fd = -1;
}

int qfl_usb_read_pose(qfl_link *l, qf_wire_pose *pose)
{
    struct qfl_usb *u = l->usb;
    if (!u) return -1;
    if (qf_usb_rx_next(&l->usb_rx, pose)) return 1;
    struct timeval zero = {0, 0};
    int rc = libusb_handle_events_timeout_completed(u->ctx, &zero, NULL);
    if (qf_usb_rx_next(&l->usb_rx, pose)) return 1;
    if (u->gone || rc == LIBUSB_ERROR_NO_DEVICE)
        return usb_fail(l, "device gone", LIBUSB_ERROR_NO_DEVICE);
    return 0;
}

#endif
