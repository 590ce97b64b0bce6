/* Links of the host bridge (link.h): serial (termios), UDP, stdout, capture
 * files. */
#define _DEFAULT_SOURCE /* cfmakeraw, the Linux baud constants, getaddrinfo */
#include "link.h"

#include <errno.h>
#include <fcntl.h>
#include <netdb.h>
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

int qfl_parse(qfl_link *l, const char *spec, int output)
{
    memset(l, 0, sizeof *l);
    l->fd = -1;
    l->output = output;
    l->csv_device = 0;
    l->backoff_max_ns = QFL_BACKOFF_MAX_NS;
    qf_wire_stream_init(&l->stream);
    if (strncmp(spec, "serial:", 7) == 0) {
        const char *p = spec + 7, *comma = strrchr(p, ',');
        l->kind = QFL_SERIAL;
        l->baud = 115200;
        if (comma) {
            char *end;
            long b = strtol(comma + 1, &end, 10);
            if (*end || b <= 0 || b > 4000000) return set_err(l, "bad baud rate", comma + 1);
            l->baud = (int)b;
        }
        size_t n = comma ? (size_t)(comma - p) : strlen(p);
        if (n == 0 || copy_str(l->path, sizeof l->path, p, n)) return set_err(l, "bad path", spec);
        return 0;
    }
    if (strncmp(spec, "udp:", 4) == 0) {
        const char *p = spec + 4, *colon = strrchr(p, ':');
        l->kind = QFL_UDP;
        if (!colon && output) return set_err(l, "udp output needs HOST:PORT", spec);
        const char *port = colon ? colon + 1 : p;
        if (colon && copy_str(l->host, sizeof l->host, p, (size_t)(colon - p)))
            return set_err(l, "host name too long", spec);
        if (!*port || copy_str(l->port, sizeof l->port, port, strlen(port)))
            return set_err(l, "bad port", spec);
        if (l->host[0] == '[') { /* [::1]:PORT */
            size_t hn = strlen(l->host);
            if (hn < 2 || l->host[hn - 1] != ']') return set_err(l, "bad host", spec);
            memmove(l->host, l->host + 1, hn - 2);
            l->host[hn - 2] = '\0';
        }
        return 0;
    }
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
    return set_err(l, "unknown link (serial:, udp:, stdout, file:)", spec);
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

static int open_serial(qfl_link *l)
{
    speed_t sp = baud_constant(l->baud);
    if (sp == B0) return set_err(l, "unsupported baud rate", NULL);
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

int qfl_open(qfl_link *l)
{
    int rc = 0;
    l->in_len = l->in_pos = 0;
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
    if (l->fd >= 0 && l->kind != QFL_STDOUT) close(l->fd);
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

int qfl_read_pose(qfl_link *l, qf_wire_pose *pose)
{
    if (!l->is_up) return -1;
    if (l->kind == QFL_FILE) return read_file_pose(l, pose);
    for (;;) {
        while (l->in_pos < l->in_len) {
            size_t used;
            int got = qf_wire_stream_feed(&l->stream, l->in + l->in_pos, l->in_len - l->in_pos,
                                          &used, pose);
            l->in_pos += used;
            if (got) return 1;
        }
        ssize_t n = read(l->fd, l->in, sizeof l->in);
        if (n > 0) {
            l->in_len = (size_t)n;
            l->in_pos = 0;
            l->stats.bytes_in += (uint64_t)n;
            continue;
        }
        l->in_len = l->in_pos = 0;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return 0;
        if (n == 0 && l->kind == QFL_UDP) return 0; /* an empty datagram */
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
