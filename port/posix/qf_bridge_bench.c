/* SPDX-License-Identifier: MIT */
/*
 * qf-bridge-bench: frame-in -> frame-out latency, throughput and CPU cost
 * of qf-bridge at N devices x R Hz, over pseudo-terminals or UDP loopback.
 *
 *   qf-bridge-bench [--transport pty|udp] [--devices 16] [--rate-hz 1000]
 *                   [--seconds 2] [--bridge build/qf-bridge] [-- chain settings]
 *
 * The bench is the tracker and the consumer: every 1/R s it sends one frame
 * per device, stamped with CLOCK_MONOTONIC in t_ns (the bridge copies t_ns
 * into its output frame), and reads the bridge's output back, so latency is
 * receive time - t_ns, through the link, the decoder, the filter and the
 * encoder. CPU cost is the bridge process's user+system time per frame.
 * Prints figures only: timings on a shared machine are not asserted.
 */
#define _DEFAULT_SOURCE
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <math.h>
#include <netinet/in.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "link.h"

#define MAX_SAMPLES (1 << 20)

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

static int open_pty(int *master, char *name, size_t cap)
{
    int slave;
    if (openpty(master, &slave, NULL, NULL, NULL) != 0) return -1;
    struct termios t;
    tcgetattr(slave, &t);
    cfmakeraw(&t);
    tcsetattr(slave, TCSANOW, &t);
    snprintf(name, cap, "%s", ttyname(slave));
    /* keep the slave open so the pty survives until the bridge opens it */
    fcntl(*master, F_SETFL, O_NONBLOCK);
    return slave;
}

static int udp_socket(uint16_t port, struct sockaddr_in *addr)
{
    int fd = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK, 0);
    memset(addr, 0, sizeof *addr);
    addr->sin_family = AF_INET;
    addr->sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr->sin_port = htons(port);
    if (fd >= 0 && port) {
        int sz = 1 << 20;
        setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &sz, sizeof sz);
        if (bind(fd, (struct sockaddr *)addr, sizeof *addr) != 0) return -1;
    }
    return fd;
}

int main(int argc, char **argv)
{
    const char *transport = "pty", *bridge = "build/qf-bridge";
    int devices = 16, rate = 1000;
    double seconds = 2.0;
    int first_setting = argc;
    for (int i = 1; i < argc; i += 2) { /* --option VALUE pairs */
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : "";
        if (!strcmp(a, "--")) {
            first_setting = i + 1;
            break;
        }
        if (!strcmp(a, "--transport"))
            transport = v;
        else if (!strcmp(a, "--devices"))
            devices = atoi(v);
        else if (!strcmp(a, "--rate-hz"))
            rate = atoi(v);
        else if (!strcmp(a, "--seconds"))
            seconds = atof(v);
        else if (!strcmp(a, "--bridge"))
            bridge = v;
        else {
            fprintf(stderr, "usage: qf-bridge-bench [--transport pty|udp] [--devices N] "
                            "[--rate-hz R] [--seconds S] [--bridge PATH] [-- settings]\n");
            return 2;
        }
    }
    int udp = !strcmp(transport, "udp");
    if (devices < 1 || devices > 255 || rate < 1 || rate > 100000 || !(seconds > 0)) return 2;

    /* links: tx (bench -> bridge) and rx (bridge -> bench) */
    int tx = -1, rx = -1, keep_in = -1, keep_out = -1;
    char in_spec[600], out_spec[600];
    struct sockaddr_in to_bridge, from_bridge;
    if (udp) {
        uint16_t pin = (uint16_t)(20000 + getpid() % 20000), pout = (uint16_t)(pin + 1);
        rx = udp_socket(pout, &from_bridge);
        tx = udp_socket(0, &to_bridge);
        to_bridge.sin_port = htons(pin);
        if (rx < 0 || tx < 0) {
            perror("udp");
            return 1;
        }
        snprintf(in_spec, sizeof in_spec, "udp:127.0.0.1:%u", pin);
        snprintf(out_spec, sizeof out_spec, "udp:127.0.0.1:%u", pout);
    } else {
        char a[256], b[256];
        keep_in = open_pty(&tx, a, sizeof a);
        keep_out = open_pty(&rx, b, sizeof b);
        if (keep_in < 0 || keep_out < 0) {
            perror("openpty");
            return 1;
        }
        snprintf(in_spec, sizeof in_spec, "serial:%s,4000000", a);
        snprintf(out_spec, sizeof out_spec, "serial:%s,4000000", b);
    }

    int errpipe[2];
    if (pipe(errpipe) != 0) return 1;
    pid_t pid = fork();
    if (pid == 0) {
        static char *args[256];
        int n = 0;
        args[n++] = (char *)bridge;
        args[n++] = "--in";
        args[n++] = in_spec;
        args[n++] = "--out";
        args[n++] = out_spec;
        for (int i = first_setting; i < argc && n < 250; i++)
            args[n++] = argv[i];
        args[n] = NULL;
        dup2(errpipe[1], STDERR_FILENO);
        close(errpipe[0]);
        execv(bridge, args);
        _exit(127);
    }
    close(errpipe[1]);
    usleep(300000); /* the bridge opens its links */

    static int64_t lat[MAX_SAMPLES];
    size_t nlat = 0;
    qf_wire_stream stream;
    qf_wire_stream_init(&stream);
    uint32_t seq = 0;
    uint64_t sent = 0, recv_frames = 0, send_drops = 0;
    int64_t period = 1000000000LL / rate, start = qfl_now_ns() + 10000000LL, next = start;
    int64_t end = start + (int64_t)(seconds * 1e9), drain_until = end + 200000000LL;
    uint8_t burst[256 * QF_WIRE_SERIAL_MAX];
    while (qfl_now_ns() < drain_until) {
        int64_t now = qfl_now_ns();
        if (now >= next && next < end) {
            size_t n = 0;
            for (int d = 0; d < devices; d++) {
                qf_wire_pose p;
                memset(&p, 0, sizeof p);
                p.device = (uint8_t)d;
                p.flags = QF_WIRE_F_VALID;
                p.seq = seq;
                p.t_ns = qfl_now_ns();
                double a = 0.001 * seq + d;
                p.q.w = (float)cos(a / 2);
                p.q.z = (float)sin(a / 2);
                size_t m = qf_wire_encode_serial(&p, burst + n, sizeof burst - n);
                if (udp) {
                    if (sendto(tx, burst + n, m, 0, (struct sockaddr *)&to_bridge,
                               sizeof to_bridge) != (ssize_t)m)
                        send_drops++;
                } else {
                    n += m;
                }
                sent++;
            }
            size_t off = 0;
            while (off < n) { /* a pty that is full: wait, do not drop */
                ssize_t w = write(tx, burst + off, n - off);
                if (w > 0)
                    off += (size_t)w;
                else {
                    struct pollfd pw = {tx, POLLOUT, 0};
                    poll(&pw, 1, 10);
                }
            }
            seq++;
            next += period;
            continue;
        }
        int64_t wait_ns = (next < end ? next : drain_until) - now;
        struct pollfd pr = {rx, POLLIN, 0};
        int timeout = wait_ns > 1000000 ? (int)(wait_ns / 1000000) : 0;
        if (poll(&pr, 1, timeout) <= 0) continue;
        uint8_t buf[65536];
        ssize_t r = udp ? recv(rx, buf, sizeof buf, 0) : read(rx, buf, sizeof buf);
        int64_t t_recv = qfl_now_ns();
        if (r <= 0) continue;
        size_t pos = 0;
        while (pos < (size_t)r) {
            size_t used;
            qf_wire_pose p;
            if (qf_wire_stream_feed(&stream, buf + pos, (size_t)r - pos, &used, &p)) {
                recv_frames++;
                if (nlat < MAX_SAMPLES) lat[nlat++] = t_recv - p.t_ns;
            }
            pos += used;
        }
    }
    kill(pid, SIGTERM);
    int status;
    struct rusage ru;
    wait4(pid, &status, 0, &ru);
    char errbuf[8192];
    ssize_t en = read(errpipe[0], errbuf, sizeof errbuf - 1);
    errbuf[en > 0 ? en : 0] = '\0';
    char *stats = strstr(errbuf, "qf-bridge: stats");
    uint64_t p50 = 0, p99 = 0, pmax = 0;
    if (stats) {
        char *s;
        if ((s = strstr(stats, "proc_ns_p50="))) p50 = strtoull(s + 12, NULL, 10);
        if ((s = strstr(stats, "proc_ns_p99="))) p99 = strtoull(s + 12, NULL, 10);
        if ((s = strstr(stats, "proc_ns_max="))) pmax = strtoull(s + 12, NULL, 10);
    }
    qsort(lat, nlat, sizeof lat[0], cmp_i64);
    double cpu_s = (double)ru.ru_utime.tv_sec + ru.ru_utime.tv_usec * 1e-6 +
                   (double)ru.ru_stime.tv_sec + ru.ru_stime.tv_usec * 1e-6;
    printf("%-4s %d devices x %d Hz, %.1f s: sent %" PRIu64 " received %" PRIu64
           " (%.0f frames/s)%s\n",
           transport, devices, rate, seconds, sent, recv_frames, (double)recv_frames / seconds,
           send_drops ? " (send drops)" : "");
    if (nlat)
        printf("     latency frame-in -> frame-out: p50 %.1f us  p99 %.1f us  max %.1f us\n",
               lat[nlat / 2] * 1e-3, lat[(size_t)((double)(nlat - 1) * 0.99)] * 1e-3,
               lat[nlat - 1] * 1e-3);
    printf("     bridge CPU %.3f s = %.0f ns/frame; in-bridge processing p50 %" PRIu64
           " ns p99 %" PRIu64 " ns max %" PRIu64 " ns\n",
           cpu_s, sent ? cpu_s * 1e9 / (double)sent : 0.0, p50, p99, pmax);
    if (keep_in >= 0) close(keep_in);
    if (keep_out >= 0) close(keep_out);
    return recv_frames ? 0 : 1;
}
