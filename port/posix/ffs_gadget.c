/* SPDX-License-Identifier: MIT */
/* FunctionFS device side of the USB mapping (ffs_gadget.h). */
#define _DEFAULT_SOURCE
#include "ffs_gadget.h"

#include <errno.h>
#include <fcntl.h>
#include <linux/usb/ch9.h>
#include <linux/usb/functionfs.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "usb.h"

static int gerr(qfg_gadget *g, const char *what)
{
    snprintf(g->err, sizeof g->err, "%s: %s", what, strerror(errno));
    return -1;
}

static size_t put_le32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
    return 4;
}

/* Interface and two bulk endpoints at one packet size. */
static size_t put_function(uint8_t *p, unsigned packet)
{
    const uint8_t intf[9] = {9, USB_DT_INTERFACE, 0, 0, 2, QF_USB_CLASS_VENDOR, 0, 0, 1};
    const uint8_t in[7] = {7,
                           USB_DT_ENDPOINT,
                           QF_USB_EP_IN,
                           USB_ENDPOINT_XFER_BULK,
                           (uint8_t)packet,
                           (uint8_t)(packet >> 8),
                           0};
    const uint8_t out[7] = {7,
                            USB_DT_ENDPOINT,
                            QF_USB_EP_OUT,
                            USB_ENDPOINT_XFER_BULK,
                            (uint8_t)packet,
                            (uint8_t)(packet >> 8),
                            0};
    memcpy(p, intf, sizeof intf);
    memcpy(p + 9, in, sizeof in);
    memcpy(p + 16, out, sizeof out);
    return 23;
}

int qfg_open(qfg_gadget *g, const char *dir)
{
    memset(g, 0, sizeof *g);
    g->ep0 = g->ep_in = g->ep_out = -1;
    g->pad = 1;
    snprintf(g->dir, sizeof g->dir, "%s", dir);
    char path[480];
    snprintf(path, sizeof path, "%s/ep0", dir);
    g->ep0 = open(path, O_RDWR | O_CLOEXEC);
    if (g->ep0 < 0) return gerr(g, path);

    uint8_t d[128];
    size_t n = 12;
    n += put_le32(d + n, 3); /* full-speed descriptor count */
    n += put_le32(d + n, 3); /* high-speed */
    n += put_function(d + n, QF_USB_FS_PACKET);
    n += put_function(d + n, QF_USB_HS_PACKET);
    put_le32(d, FUNCTIONFS_DESCRIPTORS_MAGIC_V2);
    put_le32(d + 4, (uint32_t)n);
    put_le32(d + 8, FUNCTIONFS_HAS_FS_DESC | FUNCTIONFS_HAS_HS_DESC);
    if (write(g->ep0, d, n) != (ssize_t)n) return gerr(g, "FunctionFS descriptors");

    static const char name[] = "qfilter tracker";
    uint8_t s[64];
    size_t m = 16;
    s[m++] = 0x09; /* language 0x0409, en-US */
    s[m++] = 0x04;
    memcpy(s + m, name, sizeof name);
    m += sizeof name;
    put_le32(s, FUNCTIONFS_STRINGS_MAGIC);
    put_le32(s + 4, (uint32_t)m);
    put_le32(s + 8, 1);  /* strings per language */
    put_le32(s + 12, 1); /* languages */
    if (write(g->ep0, s, m) != (ssize_t)m) return gerr(g, "FunctionFS strings");

    /* the endpoint files appear once the descriptors are accepted */
    snprintf(path, sizeof path, "%s/ep1", dir);
    g->ep_in = open(path, O_RDWR | O_CLOEXEC);
    if (g->ep_in < 0) return gerr(g, path);
    snprintf(path, sizeof path, "%s/ep2", dir);
    g->ep_out = open(path, O_RDWR | O_CLOEXEC);
    if (g->ep_out < 0) return gerr(g, path);
    return 0;
}

void qfg_close(qfg_gadget *g)
{
    if (g->ep_out >= 0) close(g->ep_out);
    if (g->ep_in >= 0) close(g->ep_in);
    if (g->ep0 >= 0) close(g->ep0);
    g->ep0 = g->ep_in = g->ep_out = -1;
}

int qfg_events(qfg_gadget *g, int timeout_ms)
{
    for (;;) {
        struct pollfd p = {g->ep0, POLLIN, 0};
        int r = poll(&p, 1, timeout_ms);
        if (r < 0 && errno == EINTR) return 0;
        if (r < 0) return gerr(g, "poll ep0");
        if (r == 0) return 0;
        struct usb_functionfs_event ev[4];
        ssize_t n = read(g->ep0, ev, sizeof ev);
        if (n < 0 && (errno == EINTR || errno == EAGAIN)) return 0;
        if (n < 0) return gerr(g, "read ep0");
        for (size_t i = 0; i < (size_t)n / sizeof ev[0]; i++) {
            g->events++;
            switch (ev[i].type) {
            case FUNCTIONFS_ENABLE:
                g->enabled = 1;
                g->enables++;
                break;
            case FUNCTIONFS_DISABLE:
            case FUNCTIONFS_UNBIND:
                if (g->enabled) g->disables++;
                g->enabled = 0;
                break;
            case FUNCTIONFS_SETUP: { /* no vendor requests: stall by answering the wrong way */
                uint8_t none;
                g->setups++;
                if (ev[i].u.setup.bRequestType & USB_DIR_IN) {
                    if (read(g->ep0, &none, 0) < 0) {}
                } else if (write(g->ep0, &none, 0) < 0) {
                }
                break;
            }
            default: /* bind, suspend, resume: nothing to do */
                break;
            }
        }
        timeout_ms = 0; /* take what else is queued, then return */
    }
}

int qfg_write(qfg_gadget *g, const uint8_t *data, size_t n, volatile sig_atomic_t *stop)
{
    uint8_t *buf = g->buf;
    if (n > QFG_TRANSFER_MAX) {
        snprintf(g->err, sizeof g->err, "transfer too long");
        return -1;
    }
    /* a leading delimiter after a resend starts the host on a clean frame */
    size_t off = 1, len;
    buf[0] = 0;
    memcpy(buf + 1, data, n);
    len = n + 1;
    for (int first = 1; !*stop; first = 0) {
        if (qfg_events(g, 0) < 0) return -1;
        while (!g->enabled && !*stop)
            if (qfg_events(g, 100) < 0) return -1;
        if (*stop) break;
        size_t start = first ? off : 0, count = len - start;
        /* one transfer; pad it with idle fill if it would end on a packet boundary */
        size_t send = g->pad ? qf_usb_tx_length(count, QF_USB_FS_PACKET) : count;
        if (send > count) {
            buf[len] = 0;
            g->padded++;
        }
        ssize_t w = write(g->ep_in, buf + start, send);
        if (w == (ssize_t)send) return 0;
        if (w < 0 && errno != ESHUTDOWN && errno != ENODEV && errno != EINTR && errno != EIO &&
            errno != ECONNRESET)
            return gerr(g, "write bulk IN");
        /* the host went away mid-transfer: wait for it, send it all again */
        g->enabled = 0;
        g->resent++;
    }
    return -1;
}
