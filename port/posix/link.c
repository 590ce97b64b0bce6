/* SPDX-License-Identifier: MIT */
/* Links of the host bridge (link.h): serial (termios), UDP, stdout, capture
 * files, SocketCAN; the libusb link is in link_usb.c. */
#define _DEFAULT_SOURCE /* cfmakeraw, the Linux baud constants, getaddrinfo */
#include "link.h"

#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "pose_csv.h"

int64_t qfl_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

static int set_err(qfl_link *l, const char *what, const char *detail)
{
    snprintf(l->err, sizeof l->err, "%s%s%s", what, detail ? ": " : "", detail ? detail : "");
    return -1;
}

static int copy_str(char *dst, size_t cap, const char *src, size_t n)
{
    if (n >= cap) return -1;
    memcpy(dst, src, n);
    dst[n] = '\0';
    return 0;
}

static speed_t baud_constant(int baud)
{
    static const struct {
        int baud;
        speed_t c;
    } table[] = {{9600, B9600},       {19200, B19200},     {38400, B38400},     {57600, B57600},
                 {115200, B115200},   {230400, B230400},   {460800, B460800},   {500000, B500000},
                 {921600, B921600},   {1000000, B1000000}, {1500000, B1500000}, {2000000, B2000000},
                 {3000000, B3000000}, {4000000, B4000000}};
    for (size_t i = 0; i < sizeof table / sizeof table[0]; i++)
        if (table[i].baud == baud) return table[i].c;
    return B0;
}

/* ---- link specs: every check is here, before anything opens ---------------- */

/* A decimal number of 1..9 digits in [lo, hi], nothing else (no sign, no
 * spaces, no base prefix). */
static int parse_dec(const char *t, size_t n, long lo, long hi, long *out)
{
    long v = 0;
    if (n == 0 || n > 9) return -1;
    for (size_t i = 0; i < n; i++) {
        if (t[i] < '0' || t[i] > '9') return -1;
        v = v * 10 + (t[i] - '0');
    }
    if (v < lo || v > hi) return -1;
    *out = v;
    return 0;
}

/* 1..4 hex digits, nothing else. */
static int parse_hex16(const char *t, size_t n, uint16_t *out)
{
    unsigned v = 0;
    if (n == 0 || n > 4) return -1;
    for (size_t i = 0; i < n; i++) {
        char c = t[i];
        unsigned d = c >= '0' && c <= '9'   ? (unsigned)(c - '0')
                     : c >= 'a' && c <= 'f' ? (unsigned)(c - 'a' + 10)
                     : c >= 'A' && c <= 'F' ? (unsigned)(c - 'A' + 10)
                                            : 16u;
        if (d > 15) return -1;
        v = v * 16u + d;
    }
    *out = (uint16_t)v;
    return 0;
}

/* A host: an IPv4 literal (dotted quad, each part 0..255), an IPv6 literal,
 * or a DNS name (labels of letters, digits, '-' and '_' (container and
 * service names have them), 1..63 characters, not
 * starting or ending with '-'; at most 253 characters; not all digits and
 * dots, which would be a malformed IPv4 address). A name that does not
 * resolve yet is a runtime matter (retried); a malformed one is a usage error. */
static int valid_host(const char *h)
{
    unsigned char buf[sizeof(struct in6_addr)];
    size_t n = strlen(h);
    if (n == 0 || n > 253) return 0;
    if (strchr(h, ':')) return inet_pton(AF_INET6, h, buf) == 1;
    if (strspn(h, "0123456789.") == n) return inet_pton(AF_INET, h, buf) == 1;
    for (const char *label = h; *label;) {
        size_t ln = strcspn(label, ".");
        if (ln == 0 || ln > 63 || label[0] == '-' || label[ln - 1] == '-') return 0;
        for (size_t i = 0; i < ln; i++) {
            char c = label[i];
            if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                  c == '-' || c == '_'))
                return 0;
        }
        label += ln;
        if (*label == '.' && *++label == '\0') break; /* one trailing dot: a rooted name */
    }
    return 1;
}

/* A Linux interface name (dev_valid_name): 1..IFNAMSIZ-1 bytes, not "." or
 * "..", no '/', ':' or white space. */
static int valid_iface(const char *p, size_t n)
{
    if (n == 0 || n >= IFNAMSIZ) return 0;
    if ((n == 1 && p[0] == '.') || (n == 2 && p[0] == '.' && p[1] == '.')) return 0;
    for (size_t i = 0; i < n; i++)
        if (p[i] == '/' || p[i] == ':' || p[i] == ' ' || (p[i] >= '\t' && p[i] <= '\r')) return 0;
    return 1;
}

static int parse_serial(qfl_link *l, const char *spec)
{
    const char *p = spec + 7, *comma = strrchr(p, ',');
    l->kind = QFL_SERIAL;
    l->baud = 115200;
    if (comma) {
        long b;
        const char *t = comma + 1;
        if (parse_dec(t, strlen(t), 1, 4000000, &b) || baud_constant((int)b) == B0)
            return set_err(l, "unsupported baud rate (9600..4000000, a standard rate)", spec);
        l->baud = (int)b;
    }
    size_t n = comma ? (size_t)(comma - p) : strlen(p);
    if (n == 0 || copy_str(l->path, sizeof l->path, p, n)) return set_err(l, "bad path", spec);
    return 0;
}

static int parse_udp(qfl_link *l, const char *spec)
{
    const char *p = spec + 4, *colon = strrchr(p, ':');
    long port;
    l->kind = QFL_UDP;
    if (!colon && l->output) return set_err(l, "udp output needs HOST:PORT", spec);
    const char *port_text = colon ? colon + 1 : p;
    if (parse_dec(port_text, strlen(port_text), 1, 65535, &port))
        return set_err(l, "bad UDP port (1..65535)", spec);
    snprintf(l->port, sizeof l->port, "%ld", port);
    if (!colon) return 0; /* input on every address */
    if (copy_str(l->host, sizeof l->host, p, (size_t)(colon - p)))
        return set_err(l, "host name too long", spec);
    if (l->host[0] == '[') { /* [::1]:PORT */
        size_t hn = strlen(l->host);
        if (hn < 2 || l->host[hn - 1] != ']') return set_err(l, "bad host", spec);
        memmove(l->host, l->host + 1, hn - 2);
        l->host[hn - 2] = '\0';
    }
    if (!valid_host(l->host))
        return set_err(l, "bad host (an IPv4 or IPv6 address or a name)", spec);
    return 0;
}

static int parse_can(qfl_link *l, const char *spec)
{
    const char *p = spec + 4, *comma = strchr(p, ',');
    size_t n = comma ? (size_t)(comma - p) : strlen(p);
    l->kind = QFL_CAN;
    l->can_base = QF_CAN_DEFAULT_BASE;
    if (!valid_iface(p, n) || copy_str(l->iface, sizeof l->iface, p, n))
        return set_err(l, "bad CAN interface", spec);
    while (comma) {
        const char *opt = comma + 1;
        comma = strchr(opt, ',');
        size_t on = comma ? (size_t)(comma - opt) : strlen(opt);
        if (on == 2 && !strncmp(opt, "fd", 2)) {
            l->can_fd = 1;
        } else if (on > 5 && !strncmp(opt, "base=", 5)) {
            const char *num = opt + 5;
            size_t nn = on - 5;
            long b = -1; /* decimal or 0x hex */
            uint16_t h;
            if (nn > 2 && num[0] == '0' && (num[1] == 'x' || num[1] == 'X')) {
                if (parse_hex16(num + 2, nn - 2, &h) == 0) b = h;
            } else if (parse_dec(num, nn, 0, (long)QF_CAN_BASE_MAX, &b) != 0) {
                b = -1;
            }
            if (b < 0 || b > (long)QF_CAN_BASE_MAX)
                return set_err(l, "CAN base must be 0..0x3FF", spec);
            l->can_base = (uint16_t)b;
        } else {
            return set_err(l, "unknown CAN option (fd, base=N)", spec);
        }
    }
    return 0;
}

static int parse_usb(qfl_link *l, const char *spec)
{
    const char *p = spec + 4, *colon = strchr(p, ':');
    if (l->output) return set_err(l, "usb: is an input", NULL);
    /* a build without libusb can never open it: a usage error, not a retry */
    if (!qfl_usb_supported())
        return set_err(l,
                       "usb: this build has no USB support (built without libusb-1.0: "
                       "install libusb-1.0-0-dev, then make rebuilds it)",
                       NULL);
    if (!colon || parse_hex16(p, (size_t)(colon - p), &l->usb_vid))
        return set_err(l, "bad USB VID (1..4 hex digits)", spec);
    if (parse_hex16(colon + 1, strlen(colon + 1), &l->usb_pid))
        return set_err(l, "bad USB PID (1..4 hex digits)", spec);
    l->kind = QFL_USB;
    qf_usb_rx_init(&l->usb_rx);
    return 0;
}

int qfl_parse(qfl_link *l, const char *spec, int output)
{
    memset(l, 0, sizeof *l);
    l->fd = -1;
    l->output = output;
    l->csv_device = 0;
    l->backoff_max_ns = QFL_BACKOFF_MAX_NS;
    qf_wire_stream_init(&l->stream);
    if (strncmp(spec, "serial:", 7) == 0) return parse_serial(l, spec);
    if (strncmp(spec, "udp:", 4) == 0) return parse_udp(l, spec);
    if (strcmp(spec, "stdout") == 0 || strcmp(spec, "stdout:raw") == 0) {
        if (!output) return set_err(l, "stdout is an output", NULL);
        l->kind = QFL_STDOUT;
        l->raw = spec[6] == ':';
        return 0;
    }
    if (strncmp(spec, "file:", 5) == 0) {
        if (output) return set_err(l, "file: is an input", NULL);
        l->kind = QFL_FILE;
        if (!spec[5] || copy_str(l->path, sizeof l->path, spec + 5, strlen(spec + 5)))
            return set_err(l, "bad capture path", spec);
        return 0;
    }
    if (strncmp(spec, "can:", 4) == 0) return parse_can(l, spec);
    if (strncmp(spec, "usb:", 4) == 0) return parse_usb(l, spec);
    return set_err(l, "unknown link (serial:, udp:, stdout, file:, can:, usb:)", spec);
}

static int open_serial(qfl_link *l)
{
    speed_t sp = baud_constant(l->baud); /* checked by qfl_parse */
    int fd = open(l->path, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return set_err(l, l->path, strerror(errno));
    struct termios t;
    if (tcgetattr(fd, &t) != 0) {
        close(fd);
        return set_err(l, "not a terminal", l->path);
    }
    cfmakeraw(&t); /* 8N1, no echo, no line editing, no CR/LF mapping */
    t.c_cflag |= CLOCAL | CREAD;
    /* VMIN 1: with O_NONBLOCK an empty port reads as EAGAIN, so a read of 0
     * bytes means hang-up (VMIN 0 would return 0 for "no data" too) */
    t.c_cc[VMIN] = 1;
    t.c_cc[VTIME] = 0;
    cfsetispeed(&t, sp);
    cfsetospeed(&t, sp);
    if (tcsetattr(fd, TCSANOW, &t) != 0) {
        close(fd);
        return set_err(l, "tcsetattr", strerror(errno));
    }
    l->fd = fd;
    return 0;
}

static int open_udp(qfl_link *l)
{
    struct addrinfo hints, *res = NULL;
    memset(&hints, 0, sizeof hints);
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_DGRAM;
    if (!l->output) hints.ai_flags = AI_PASSIVE;
    int rc = getaddrinfo(l->host[0] ? l->host : NULL, l->port, &hints, &res);
    if (rc != 0) return set_err(l, "udp address", gai_strerror(rc));
    int fd = socket(res->ai_family, res->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        freeaddrinfo(res);
        return set_err(l, "socket", strerror(errno));
    }
    rc = l->output ? connect(fd, res->ai_addr, res->ai_addrlen)
                   : bind(fd, res->ai_addr, res->ai_addrlen);
    freeaddrinfo(res);
    if (rc != 0) {
        close(fd);
        return set_err(l, l->output ? "connect" : "bind", strerror(errno));
    }
    if (!l->output) { /* room for bursts of 16 devices at 1 kHz */
        int sz = 1 << 20;
        setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &sz, sizeof sz);
    }
    l->fd = fd;
    return 0;
}

/* A raw CAN socket bound to the interface. Input takes classic and FD
 * frames (FD when the interface's MTU allows) and error frames of every
 * class, so bus errors are seen and counted rather than silently missed. */
static int open_can(qfl_link *l)
{
    unsigned ifindex = if_nametoindex(l->iface);
    if (ifindex == 0) return set_err(l, l->iface, strerror(errno));
    int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) return set_err(l, "CAN socket", strerror(errno));
    int on = 1;
    l->can_fd_ok = setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) == 0;
    if (l->can_fd && !l->can_fd_ok) {
        close(fd);
        return set_err(l, "CAN FD not supported", strerror(errno));
    }
    if (!l->output) {
        can_err_mask_t err_mask = CAN_ERR_MASK;
        setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask);
        int sz = 1 << 20; /* bursts of many devices while the loop is busy */
        setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &sz, sizeof sz);
    } else {
        /* a sender does not read its own bus */
        setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, NULL, 0);
    }
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = (int)ifindex;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) != 0) {
        close(fd);
        return set_err(l, "CAN bind", strerror(errno));
    }
    l->fd = fd;
    return 0;
}

int qfl_can_send(qfl_link *l, const qf_can_frame *f)
{
    struct canfd_frame raw;
    memset(&raw, 0, sizeof raw);
    raw.can_id = (f->id & CAN_EFF_MASK) | CAN_EFF_FLAG;
    raw.len = f->len;
    memcpy(raw.data, f->data, f->len <= CANFD_MAX_DLEN ? f->len : CANFD_MAX_DLEN);
    size_t mtu = CAN_MTU;
    if (f->fd) {
        raw.flags = CANFD_BRS;
        mtu = CANFD_MTU;
    }
    ssize_t n = write(l->fd, &raw, mtu);
    if (n == (ssize_t)mtu) {
        l->stats.can_frames_out++;
        l->stats.bytes_out += f->len;
        return 0;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS || errno == EINTR))
        return 1;
    if (n < 0 && errno == ENETDOWN) { /* interface down (or bus-off): the frame is gone */
        l->stats.can_net_down++;
        return 2;
    }
    set_err(l, "CAN write", n < 0 ? strerror(errno) : "short write");
    return -1;
}

int qfl_can_send_error(qfl_link *l, uint32_t err_class)
{
    struct can_frame raw;
    memset(&raw, 0, sizeof raw);
    raw.can_id = CAN_ERR_FLAG | (err_class & CAN_ERR_MASK);
    raw.len = CAN_ERR_DLC;
    ssize_t n = write(l->fd, &raw, CAN_MTU);
    if (n == (ssize_t)CAN_MTU) return 0;
    if (n < 0 && (errno == EAGAIN || errno == ENOBUFS || errno == EINTR)) return 1;
    set_err(l, "CAN write", n < 0 ? strerror(errno) : "short write");
    return -1;
}

/* Next CAN frame into the reassembler: 1 pose, 0 none now, -1 down. */
static int read_can_pose(qfl_link *l, qf_wire_pose *pose)
{
    for (;;) {
        struct canfd_frame raw;
        ssize_t n = read(l->fd, &raw, sizeof raw);
        if (n < 0) {
            if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return 0;
            if (errno == ENETDOWN) { /* reported once when the interface goes down */
                l->stats.can_net_down++;
                return 0;
            }
            set_err(l, l->iface, strerror(errno));
            return -1; /* ENODEV: the interface is gone; re-bind by name later */
        }
        if (n != (ssize_t)CAN_MTU && n != (ssize_t)CANFD_MTU) continue;
        l->stats.can_frames_in++;
        l->stats.bytes_in += raw.len;
        if (raw.can_id & CAN_ERR_FLAG) {
            l->stats.can_error_frames++;
            if (raw.can_id & CAN_ERR_BUSOFF) l->stats.can_bus_off++;
            continue;
        }
        qf_can_frame f;
        f.fd = n == (ssize_t)CANFD_MTU;
        f.len = raw.len <= sizeof f.data ? raw.len : (uint8_t)sizeof f.data;
        memcpy(f.data, raw.data, f.len);
        /* a standard (11-bit) or remote frame is never ours: an id above
         * the 29-bit range makes the reassembler count it as foreign */
        f.id = (raw.can_id & CAN_EFF_FLAG) && !(raw.can_id & CAN_RTR_FLAG)
                   ? (raw.can_id & CAN_EFF_MASK)
                   : 0xFFFFFFFFu;
        if (qf_can_reasm_push(&l->reasm, &f, pose)) return 1;
    }
}

/* Queued CAN frames (qf_can_frame records in l->out) go out whole. */
static int flush_can(qfl_link *l)
{
    size_t off = 0;
    while (off + sizeof(qf_can_frame) <= l->out_len) {
        qf_can_frame f;
        memcpy(&f, l->out + off, sizeof f);
        int r = qfl_can_send(l, &f);
        if (r == 1) break;
        if (r < 0) return -1;
        if (r == 2) l->stats.dropped_out++;
        off += sizeof f;
    }
    memmove(l->out, l->out + off, l->out_len - off);
    l->out_len -= off;
    return 0;
}

static int write_can_pose(qfl_link *l, const qf_wire_pose *pose)
{
    qf_can_frame f[QF_CAN_FRAGMENTS];
    size_t nf = 0;
    if (l->can_fd)
        nf = qf_can_encode_fd(pose, l->can_base, &f[0]) == QF_WIRE_OK ? 1u : 0u;
    else
        nf = qf_can_fragment(pose, l->can_base, f, QF_CAN_FRAGMENTS);
    if (nf == 0 || sizeof l->out - l->out_len < nf * sizeof f[0]) {
        l->stats.dropped_out++; /* the bus is not draining: drop whole poses */
        return 1;
    }
    memcpy(l->out + l->out_len, f, nf * sizeof f[0]);
    l->out_len += nf * sizeof f[0];
    return flush_can(l);
}

int qfl_open(qfl_link *l)
{
    int rc = 0;
    l->in_len = l->in_pos = 0;
    l->dgram_open = 0;
    l->out_len = 0;
    /* a reconnect starts a fresh frame: the partial one is gone */
    qf_wire_stream_stats keep = l->stream.stats;
    qf_wire_stream_init(&l->stream);
    l->stream.stats = keep;
    switch (l->kind) {
    case QFL_SERIAL:
        rc = open_serial(l);
        break;
    case QFL_UDP:
        rc = open_udp(l);
        break;
    case QFL_STDOUT:
        l->fd = STDOUT_FILENO;
        if (!l->raw) l->csv = stdout;
        break;
    case QFL_CAN: {
        qf_can_stats keep_can = l->reasm.stats;
        qf_can_reasm_init(&l->reasm, l->can_base);
        l->reasm.stats = keep_can;
        rc = open_can(l);
        break;
    }
    case QFL_USB:
        qf_usb_rx_restart(&l->usb_rx);
        rc = qfl_usb_open(l);
        break;
    case QFL_FILE:
        if (qfc_open(&l->reader, l->path, QFC_AUTO) != 0)
            rc = set_err(l, qfc_error(&l->reader), NULL);
        l->rec.ndev = 0;
        l->rec_next_dev = 0;
        break;
    }
    if (rc != 0) {
        l->stats.open_failures++;
        return -1;
    }
    l->is_up = 1;
    l->stats.opens++;
    l->backoff_ns = 0;
    return 0;
}

void qfl_close(qfl_link *l)
{
    if (l->kind == QFL_FILE && l->is_up) qfc_close(&l->reader);
    if (l->csv) fflush(l->csv);
    if (l->kind == QFL_USB) {
        qfl_usb_close(l);
    } else if (l->fd >= 0 && l->kind != QFL_STDOUT) {
        close(l->fd);
    }
    l->fd = -1;
    l->is_up = 0;
}

void qfl_down(qfl_link *l, int64_t now_ns)
{
    if (l->is_up) l->stats.downs++;
    qfl_close(l);
    l->backoff_ns = l->backoff_ns ? l->backoff_ns * 2 : QFL_BACKOFF_MIN_NS;
    if (l->backoff_ns > l->backoff_max_ns) l->backoff_ns = l->backoff_max_ns;
    l->retry_at_ns = now_ns + l->backoff_ns;
}

int qfl_retry(qfl_link *l, int64_t now_ns)
{
    if (l->is_up) return 1;
    if (now_ns < l->retry_at_ns) return 0;
    int64_t backoff = l->backoff_ns;
    if (qfl_open(l) == 0) return 1;
    l->backoff_ns = backoff;
    qfl_down(l, now_ns);
    return 0;
}

int qfl_poll_fd(const qfl_link *l)
{
    if (!l->is_up || l->kind == QFL_FILE) return -1;
    return l->fd;
}

size_t qfl_pending(const qfl_link *l) { return l->out_len; }

/* File input: one pose per device of each record. */
static int read_file_pose(qfl_link *l, qf_wire_pose *pose)
{
    if (l->rec_next_dev >= l->rec.ndev) {
        int got = qfc_next(&l->reader, &l->rec);
        if (got < 0) {
            set_err(l, qfc_error(&l->reader), NULL);
            return -1;
        }
        if (got == 0) return -2;
        l->rec_next_dev = 0;
        l->rec_index++;
    }
    int d = l->rec_next_dev++;
    memset(pose, 0, sizeof *pose);
    pose->device = (uint8_t)d;
    pose->flags = QF_WIRE_F_VALID;
    if (l->rec.dev[d].has_p) {
        pose->flags |= QF_WIRE_F_POSITION;
        pose->p = l->rec.dev[d].p;
    }
    pose->seq = l->rec_index - 1;
    pose->t_ns = l->rec.t_ns;
    pose->q = l->rec.dev[d].q;
    return 1;
}

static uint64_t fnv1a(uint64_t h, const void *data, size_t n)
{
    const uint8_t *b = data;
    for (size_t i = 0; i < n; i++)
        h = (h ^ b[i]) * 1099511628211ull;
    return h;
}

/* FNV-1a of the sender's family, address and port: equal keys, same
 * socket. Never 0 (0: not a datagram link). */
static uint64_t source_key(const struct sockaddr_storage *a)
{
    uint64_t h = fnv1a(14695981039346656037ull, &a->ss_family, sizeof a->ss_family);
    if (a->ss_family == AF_INET) {
        const struct sockaddr_in *v4 = (const struct sockaddr_in *)a;
        h = fnv1a(h, &v4->sin_addr, sizeof v4->sin_addr);
        h = fnv1a(h, &v4->sin_port, sizeof v4->sin_port);
    } else if (a->ss_family == AF_INET6) {
        const struct sockaddr_in6 *v6 = (const struct sockaddr_in6 *)a;
        h = fnv1a(h, &v6->sin6_addr, sizeof v6->sin6_addr);
        h = fnv1a(h, &v6->sin6_port, sizeof v6->sin6_port);
        h = fnv1a(h, &v6->sin6_scope_id, sizeof v6->sin6_scope_id);
    }
    return h ? h : 1u;
}

int qfl_read_pose(qfl_link *l, qf_wire_pose *pose)
{
    if (!l->is_up) return -1;
    if (l->kind == QFL_FILE) return read_file_pose(l, pose);
    if (l->kind == QFL_CAN) return read_can_pose(l, pose);
    if (l->kind == QFL_USB) return qfl_usb_read_pose(l, pose);
    for (;;) {
        while (l->in_pos < l->in_len) {
            size_t used;
            int got = qf_wire_stream_feed(&l->stream, l->in + l->in_pos, l->in_len - l->in_pos,
                                          &used, pose);
            l->in_pos += used;
            if (got) return 1;
        }
        if (l->dgram_open) { /* its end ends the frame: cut short, it costs itself only */
            static const uint8_t delimiter = 0;
            l->dgram_open = 0;
            if (l->stream.started) {
                int got = qf_wire_stream_feed(&l->stream, &delimiter, 1, NULL, pose);
                l->stream.stats.bytes--; /* not a byte that came in */
                if (got) return 1;
            }
        }
        ssize_t n;
        if (l->kind == QFL_UDP) {
            struct sockaddr_storage from;
            memset(&from, 0, sizeof from);
            socklen_t from_len = sizeof from;
            n = recvfrom(l->fd, l->in, sizeof l->in, 0, (struct sockaddr *)&from, &from_len);
            if (n >= 0) {
                l->src_key = source_key(&from);
                l->dgram_open = 1;
                if (n == 0) continue; /* an empty datagram */
            }
        } else {
            n = read(l->fd, l->in, sizeof l->in);
        }
        if (n > 0) {
            l->in_len = (size_t)n;
            l->in_pos = 0;
            l->stats.bytes_in += (uint64_t)n;
            continue;
        }
        l->in_len = l->in_pos = 0;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return 0;
        set_err(l, n == 0 ? "end of stream" : strerror(errno), l->path);
        return -1; /* EOF or EIO: the port went away (a pty whose master closed) */
    }
}

int qfl_flush(qfl_link *l)
{
    if (l->csv) {
        fflush(l->csv);
        return 0;
    }
    if (l->kind == QFL_CAN) return flush_can(l);
    size_t off = 0;
    while (off < l->out_len) {
        ssize_t n = write(l->fd, l->out + off, l->out_len - off);
        if (n > 0) {
            off += (size_t)n;
            l->stats.bytes_out += (uint64_t)n;
            continue;
        }
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) break;
        set_err(l, strerror(errno), l->path);
        return -1;
    }
    memmove(l->out, l->out + off, l->out_len - off);
    l->out_len -= off;
    return 0;
}

int qfl_write_pose(qfl_link *l, const qf_wire_pose *pose)
{
    if (!l->is_up) {
        l->stats.dropped_out++;
        return 1;
    }
    if (l->csv) {
        if (l->csv_device >= 0 && pose->device != l->csv_device) return 0;
        if (!l->csv_started) {
            l->csv_started = 1;
            l->csv_has_p = (pose->flags & QF_WIRE_F_POSITION) != 0;
            qfo_csv_header(l->csv, l->csv_has_p);
        }
        qf_pose out;
        out.q = pose->q;
        out.p = pose->p;
        qfo_csv_row(l->csv, pose->t_ns, &out, (qf_status)pose->status, l->csv_has_p);
        return 0;
    }
    if (l->kind == QFL_CAN) return write_can_pose(l, pose);
    uint8_t frame[QF_WIRE_SERIAL_MAX];
    size_t n = qf_wire_encode_serial(pose, frame, sizeof frame);
    if (n == 0) {
        l->stats.dropped_out++;
        return 1;
    }
    if (l->kind == QFL_UDP) {
        ssize_t w = send(l->fd, frame, n, 0);
        if (w == (ssize_t)n) {
            l->stats.bytes_out += n;
            return 0;
        }
        l->stats.dropped_out++; /* nobody listening (ECONNREFUSED) or full: a datagram is lost */
        return 1;
    }
    if (sizeof l->out - l->out_len < n && qfl_flush(l) != 0) return -1;
    if (sizeof l->out - l->out_len < n) {
        l->stats.dropped_out++; /* the port is not draining: drop, never block the loop */
        return 1;
    }
    memcpy(l->out + l->out_len, frame, n);
    l->out_len += n;
    return qfl_flush(l);
}
