/* SPDX-License-Identifier: MIT */
/*
 * qf-devctl: the host side of the control frames (port/wire/ctl.h,
 * docs/wire-format.md "Control frames") for a device that filters on the
 * link itself (port/cortex-m/device): set a device's chain from settings
 * text, reset it, or read the link's statistics.
 *
 *   qf-devctl --link serial:PATH[,BAUD] [--timeout-ms MS] [--token N] COMMAND
 *     --configure-device ID "settings"   settings text in chunks of up to 52
 *                                        bytes, each acknowledged
 *     --reset-device ID
 *     --stats ID                         prints "qf-devctl: stats key=value ..."
 *     --profile ID                       cost per frame since the last --profile (and
 *                                        restarts it): "qf-devctl: profile key=value ..."
 *
 * Pose frames arriving meanwhile (the device's filtered output) are skipped.
 * Every wait is bounded by --timeout-ms (default 5000) per acknowledgement.
 * Prints one line per acknowledgement on stdout: "qf-devctl: ack device D op
 * OP status NAME". Exit: 0 acknowledged with status ok, 1 acknowledged with
 * another status (e.g. err_param: the settings were refused and the device kept
 * its chain), 2 bad usage, 3 no acknowledgement in time or a link error.
 */
#define _DEFAULT_SOURCE
#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "ctl.h"
#include "link.h"

static const char *const stat_names[QF_CTL_STATS_COUNT] = {
    "frames_in",     "frames_out", "crc_errors", "cobs_errors", "length_errors",
    "format_errors", "oversize",   "resyncs",    "out_drops",   "rejected",
    "rx_overflow",   "control",    "worst_units"};

static const char *const prof_names[QF_CTL_PROF_COUNT] = {
    "frames", "min",         "max",      "mean_x10", "io_min",
    "io_max", "io_mean_x10", "step_min", "step_max", "step_mean_x10"};

static const char *status_name(uint8_t st)
{
    switch (st) {
    case QF_CTL_ST_MORE:
        return "more";
    case QF_CTL_ST_DEVICE:
        return "device";
    case QF_CTL_ST_OP:
        return "op";
    case QF_CTL_ST_SEQUENCE:
        return "sequence";
    default:
        return qf_status_str((qf_status)st);
    }
}

static const char *op_name(uint8_t op)
{
    switch (op & (uint8_t)~QF_CTL_ACK) {
    case QF_CTL_OP_CONFIGURE:
        return "configure";
    case QF_CTL_OP_RESET:
        return "reset";
    case QF_CTL_OP_STATS:
        return "stats";
    case QF_CTL_OP_PROFILE:
        return "profile";
    }
    return "unknown";
}

static int write_all(int fd, const uint8_t *p, size_t n, int timeout_ms)
{
    int64_t end = qfl_now_ns() + (int64_t)timeout_ms * 1000000;
    while (n) {
        ssize_t w = write(fd, p, n);
        if (w > 0) {
            p += w;
            n -= (size_t)w;
            continue;
        }
        if (w < 0 && errno != EAGAIN && errno != EINTR) return -1;
        int64_t left = (end - qfl_now_ns()) / 1000000;
        if (left <= 0) return -1;
        struct pollfd pf = {fd, POLLOUT, 0};
        poll(&pf, 1, (int)left);
    }
    return 0;
}

/* Send one request and wait (bounded) for its acknowledgement. 0 with *ack,
 * -1 on timeout or link error. */
static int transact(int fd, qf_wire_stream *s, const qf_ctl_frame *req, qf_ctl_frame *ack,
                    int timeout_ms)
{
    uint8_t out[QF_WIRE_STREAM_MAX * 2];
    size_t n = qf_ctl_encode_serial(req, out + 1, sizeof out - 1);
    if (n == 0) return -1;
    out[0] = 0; /* a delimiter first: the device drops whatever partial frame it holds */
    if (write_all(fd, out, n + 1, timeout_ms) != 0) return -1;
    int64_t end = qfl_now_ns() + (int64_t)timeout_ms * 1000000;
    for (;;) {
        int64_t left = (end - qfl_now_ns()) / 1000000;
        if (left <= 0) return -1;
        struct pollfd pf = {fd, POLLIN, 0};
        if (poll(&pf, 1, (int)left) <= 0) continue;
        uint8_t buf[512];
        ssize_t r = read(fd, buf, sizeof buf);
        if (r < 0 && (errno == EAGAIN || errno == EINTR)) continue;
        if (r <= 0) return -1;
        size_t off = 0;
        while (off < (size_t)r) {
            size_t used = 0;
            qf_wire_pose pose;
            qf_ctl_frame c;
            qf_wire_kind k =
                qf_wire_stream_feed_any(s, buf + off, (size_t)r - off, &used, &pose, &c);
            off += used;
            if (k == QF_WIRE_CONTROL && c.op == (req->op | QF_CTL_ACK) && c.device == req->device &&
                c.token == req->token && c.offset == req->offset) {
                *ack = c;
                return 0; /* bytes after it are this tool's to ignore */
            }
        }
    }
}

static void usage(FILE *f)
{
    fputs("usage: qf-devctl --link serial:PATH[,BAUD] [--timeout-ms MS] [--token N] COMMAND\n"
          "  --configure-device ID \"settings\"  set the device's chain (chain.h settings text)\n"
          "  --reset-device ID                 restart the device's chain\n"
          "  --stats ID                        the link's statistics\n"
          "  --profile ID                      instructions per frame since the last --profile\n"
          "Exit: 0 ok, 1 refused (status printed), 2 bad usage, 3 no answer / link error.\n",
          f);
}

static int parse_id(const char *s, uint8_t *id)
{
    char *end;
    long v = strtol(s, &end, 0);
    if (!*s || *end || v < 0 || v > 255) return -1;
    *id = (uint8_t)v;
    return 0;
}

int main(int argc, char **argv)
{
    const char *link_spec = NULL, *settings = NULL;
    int op = 0, timeout_ms = 5000;
    long token = 1;
    uint8_t id = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help")) {
            usage(stdout);
            return 0;
        } else if (!strcmp(a, "--link") && i + 1 < argc) {
            link_spec = argv[++i];
        } else if (!strcmp(a, "--timeout-ms") && i + 1 < argc) {
            timeout_ms = atoi(argv[++i]);
        } else if (!strcmp(a, "--token") && i + 1 < argc) {
            token = strtol(argv[++i], NULL, 0) & 0xFFFF;
        } else if (!strcmp(a, "--configure-device") && i + 2 < argc && !op) {
            op = QF_CTL_OP_CONFIGURE;
            if (parse_id(argv[++i], &id) != 0) break;
            settings = argv[++i];
        } else if ((!strcmp(a, "--reset-device") || !strcmp(a, "--stats") ||
                    !strcmp(a, "--profile")) &&
                   i + 1 < argc && !op) {
            op = !strcmp(a, "--stats")     ? QF_CTL_OP_STATS
                 : !strcmp(a, "--profile") ? QF_CTL_OP_PROFILE
                                           : QF_CTL_OP_RESET;
            if (parse_id(argv[++i], &id) != 0) {
                op = 0;
                break;
            }
        } else {
            fprintf(stderr, "qf-devctl: bad argument '%s'\n", a);
            usage(stderr);
            return 2;
        }
    }
    if (!link_spec || !op || timeout_ms <= 0 || strncmp(link_spec, "serial:", 7) != 0) {
        usage(stderr);
        return 2;
    }
    if (settings && strlen(settings) > QF_CTL_TEXT_MAX) {
        fprintf(stderr, "qf-devctl: settings longer than %u bytes\n", QF_CTL_TEXT_MAX);
        return 2;
    }
    static qfl_link link;
    if (qfl_parse(&link, link_spec, 0) != 0 || qfl_open(&link) != 0) {
        fprintf(stderr, "qf-devctl: %s\n", link.err);
        return 3;
    }
    static qf_wire_stream stream;
    qf_wire_stream_init(&stream);
    qf_ctl_frame req, ack;
    memset(&req, 0, sizeof req);
    req.device = id;
    req.op = (uint8_t)op;
    req.token = (uint16_t)token;
    size_t total = settings ? strlen(settings) : 0, off = 0;
    int rc = 0;
    do {
        if (op == QF_CTL_OP_CONFIGURE) {
            size_t n = total - off > QF_CTL_PAYLOAD_MAX ? QF_CTL_PAYLOAD_MAX : total - off;
            req.offset = (uint16_t)off;
            req.len = (uint8_t)n;
            memcpy(req.payload, settings + off, n);
            off += n;
            req.flags_status = off == total ? QF_CTL_F_LAST : 0;
        }
        if (transact(link.fd, &stream, &req, &ack, timeout_ms) != 0) {
            fprintf(stderr, "qf-devctl: no acknowledgement from device %u within %d ms\n",
                    (unsigned)id, timeout_ms);
            rc = 3;
            break;
        }
        printf("qf-devctl: ack device %u op %s status %s\n", (unsigned)ack.device, op_name(ack.op),
               status_name(ack.flags_status));
        if (ack.flags_status == QF_CTL_ST_MORE && off < total) continue;
        rc = ack.flags_status == QF_OK ? 0 : 1;
        if (op == QF_CTL_OP_STATS && rc == 0 && ack.len >= 4u * QF_CTL_STATS_COUNT) {
            printf("qf-devctl: stats");
            for (unsigned k = 0; k < QF_CTL_STATS_COUNT; k++)
                printf(" %s=%lu", stat_names[k],
                       (unsigned long)qf_ctl_get_u32(ack.payload + 4u * k));
            printf("\n");
        }
        if (op == QF_CTL_OP_PROFILE && rc == 0 && ack.len >= 4u * QF_CTL_PROF_COUNT) {
            printf("qf-devctl: profile");
            for (unsigned k = 0; k < QF_CTL_PROF_COUNT; k++)
                printf(" %s=%lu", prof_names[k],
                       (unsigned long)qf_ctl_get_u32(ack.payload + 4u * k));
            printf("\n");
        }
        break;
    } while (off < total);
    qfl_close(&link);
    return rc;
}
