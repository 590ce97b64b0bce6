/* SPDX-License-Identifier: MIT */
/*
 * qf-bridge: tracker frames in, filtered frames out.
 *
 *   qf-bridge --in serial:/dev/ttyX[,BAUD] | udp:[HOST:]PORT | file:CAPTURE
 *                  | can:IFACE[,fd] | usb:VID:PID
 *             --out serial:PATH[,BAUD] | udp:HOST:PORT | stdout | stdout:raw
 *                  | can:IFACE[,fd]
 *             [--filter NAME [key=value ...]] [--config FILE]
 *             [--device N|all|auto] [--retry-max-ms MS] [--version]
 *
 * Every input frame is decoded (port/wire), checked (sequence number per
 * device: duplicates and late frames are dropped and counted; a sender that
 * restarted, shown by its run id, a new UDP source, a count far behind or
 * a count behind with the time ahead, restarts the chain: seq_check()), filtered by
 * that device's own qf_chain (created on first sight, up to
 * QFB_MAX_DEVICES) and re-emitted with the same device and sequence number,
 * its qf_status in the status byte. Rejected samples are counted and go out
 * with the chain's held (finite) output and their reject_* status, never as
 * NaN. With --out stdout the rows are qf-replay's CSV (port/common/
 * pose_csv.c, shared), for the device of --device (default auto: the rule
 * of every tool, port/common/tool_common.h). Options follow the syntax of
 * every tool: "--name V", "--name=V" and "name=V" alike.
 *
 * One poll() loop, no threads. A serial port that disappears (EOF, EIO,
 * POLLHUP), a CAN interface that is deleted or a USB device that is
 * unplugged is closed and reopened with exponential backoff until it
 * returns; the process never restarts. CAN error frames and a downed CAN
 * interface are counted and survived (link.h). SIGINT/SIGTERM stop cleanly; SIGUSR1 prints
 * the statistics to stderr, as does the exit. Exit: 0 ok, 1 runtime error,
 * 2 usage.
 */
#define _DEFAULT_SOURCE
#include <errno.h>
#include <inttypes.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "link.h"
#include "pose_csv.h"
#include "qfilter/qfilter.h"
#include "tool_common.h"

#ifndef QFB_MAX_DEVICES
#define QFB_MAX_DEVICES 32 /* filter chains held at once */
#endif
/* A frame at most this many sequence numbers behind the last one, and
 * earlier in time, is late (dropped as stale); further behind, the sender
 * restarted (power cycle, firmware reset): see seq_check(). */
#ifndef QFB_REORDER_WINDOW
#define QFB_REORDER_WINDOW 64u
#endif
#define CONFIG_MAX   65536
#define HIST_BUCKETS 1024
/* poses per loop turn when reading a capture: their serial bytes fit in
 * the half of the output queue that back-pressure keeps free */
#define FILE_BATCH 64

typedef struct device {
    uint8_t id;
    uint8_t run; /* the sender's run id (wire.h), 0: none */
    uint32_t last_seq;
    int64_t last_t; /* t_ns of the last frame filtered */
    uint64_t src;   /* link source of that frame (qfl_link.src_key) */
    /* the run before the last restart: its late frames are stale, not a restart */
    int prev_run; /* -1: no restart yet */
    uint32_t prev_last_seq;
    qf_chain chain;
} device;

typedef enum {
    SEQ_RESTART_RUN_ID = 0, /* the four restart kinds index restarts_by[] */
    SEQ_RESTART_SOURCE = 1,
    SEQ_RESTART_SEQ = 2,
    SEQ_RESTART_TIME = 3,
    SEQ_RESTART_KINDS = 4,
    SEQ_NEXT = 4,
    SEQ_DUPLICATE,
    SEQ_STALE
} seq_verdict;

typedef struct hist {
    uint64_t count[HIST_BUCKETS];
    uint64_t n, max;
} hist;

typedef struct bridge {
    qfl_link in, out;
    qf_config config;
    device dev[QFB_MAX_DEVICES];
    int ndev;
    int16_t slot_of[256]; /* device id -> index in dev[], -1 if none */
    uint64_t frames_in, frames_out, lost, duplicates, stale, seq_restarts, rejected, filter_errors,
        devices_over;
    uint64_t restarts_by[SEQ_RESTART_KINDS]; /* seq_restarts by what showed them */
    hist proc;
} bridge;

static volatile sig_atomic_t stop_requested, stats_requested;

static void on_stop(int sig)
{
    (void)sig;
    stop_requested = 1;
}

static void on_usr1(int sig)
{
    (void)sig;
    stats_requested = 1;
}

/* Log-linear histogram: exact below 16 ns, then 16 sub-buckets per power of
 * two (at most 6 % wide), enough for p50/p99 of nanosecond timings. */
static unsigned bucket_of(uint64_t v)
{
    if (v < 16) return (unsigned)v;
    unsigned e = 4;
    while (e < 63 && (v >> (e + 1)) != 0)
        e++;
    return 16u + (e - 4u) * 16u + (unsigned)((v >> (e - 4u)) & 15u);
}

static uint64_t bucket_floor(unsigned b)
{
    if (b < 16) return b;
    unsigned e = (b - 16u) / 16u + 4u, m = (b - 16u) % 16u;
    return (uint64_t)(16u + m) << (e - 4u);
}

static void hist_add(hist *h, uint64_t v)
{
    h->count[bucket_of(v)]++;
    h->n++;
    if (v > h->max) h->max = v;
}

static uint64_t hist_quantile(const hist *h, double q)
{
    if (h->n == 0) return 0;
    uint64_t want = (uint64_t)(q * (double)(h->n - 1)) + 1, seen = 0;
    for (unsigned b = 0; b < HIST_BUCKETS; b++) {
        seen += h->count[b];
        if (seen >= want) return bucket_floor(b);
    }
    return h->max;
}

static void print_stats(const bridge *b)
{
    const qf_wire_stream_stats *s =
        b->in.kind == QFL_USB ? &b->in.usb_rx.stream.stats : &b->in.stream.stats;
    fprintf(stderr,
            "qf-bridge: stats frames_in=%" PRIu64 " frames_out=%" PRIu64 " devices=%d"
            " lost=%" PRIu64 " duplicates=%" PRIu64 " stale=%" PRIu64 " seq_restarts=%" PRIu64
            " rejected=%" PRIu64 " filter_errors=%" PRIu64 " devices_over=%" PRIu64
            " crc_errors=%" PRIu64 " length_errors=%" PRIu64 " format_errors=%" PRIu64
            " cobs_errors=%" PRIu64 " oversize=%" PRIu64 " resyncs=%" PRIu64 " bytes_in=%" PRIu64
            " in_reconnects=%" PRIu64 " out_reconnects=%" PRIu64 " out_dropped=%" PRIu64
            " proc_ns_p50=%" PRIu64 " proc_ns_p99=%" PRIu64 " proc_ns_max=%" PRIu64,
            b->frames_in, b->frames_out, b->ndev, b->lost, b->duplicates, b->stale, b->seq_restarts,
            b->rejected, b->filter_errors, b->devices_over, s->crc_errors, s->length_errors,
            s->format_errors, s->cobs_errors, s->oversize, s->resyncs, b->in.stats.bytes_in,
            b->in.stats.opens ? b->in.stats.opens - 1 : 0,
            b->out.stats.opens ? b->out.stats.opens - 1 : 0, b->out.stats.dropped_out,
            hist_quantile(&b->proc, 0.5), hist_quantile(&b->proc, 0.99), b->proc.max);
    /* the same line: which rule recognised each restart (seq_check) */
    fprintf(stderr,
            " restarts_by_run_id=%" PRIu64 " restarts_by_source=%" PRIu64
            " restarts_by_seq=%" PRIu64 " restarts_by_time=%" PRIu64 "\n",
            b->restarts_by[SEQ_RESTART_RUN_ID], b->restarts_by[SEQ_RESTART_SOURCE],
            b->restarts_by[SEQ_RESTART_SEQ], b->restarts_by[SEQ_RESTART_TIME]);
    const qfl_link_stats *ls = &b->in.stats;
    if (b->in.kind == QFL_CAN) {
        const qf_can_stats *c = &b->in.reasm.stats;
        fprintf(stderr,
                "qf-bridge: can frames=%" PRIu64 " poses=%" PRIu64 " foreign=%" PRIu64
                " malformed=%" PRIu64 " duplicates=%" PRIu64 " abandoned=%" PRIu64
                " evictions=%" PRIu64 " crc_errors=%" PRIu64 " mismatches=%" PRIu64
                " error_frames=%" PRIu64 " bus_off=%" PRIu64 " net_down=%" PRIu64 "\n",
                ls->can_frames_in, c->poses, c->foreign, c->malformed, c->duplicates, c->abandoned,
                c->evictions, c->crc_errors, c->mismatches, ls->can_error_frames, ls->can_bus_off,
                ls->can_net_down);
    }
    if (b->in.kind == QFL_USB) {
        const qf_wire_stream_stats *us = &b->in.usb_rx.stream.stats;
        fprintf(stderr,
                "qf-bridge: usb transfers=%" PRIu64 " zlps=%" PRIu64 " transfer_errors=%" PRIu64
                " overruns=%" PRIu64 " frames=%" PRIu64 " crc_errors=%" PRIu64 " resyncs=%" PRIu64
                " reconnects=%" PRIu64 "\n",
                ls->usb_transfers, ls->usb_zlps, ls->usb_transfer_errors,
                b->in.usb_rx.stats.overruns, us->frames, us->crc_errors, us->resyncs,
                ls->opens ? ls->opens - 1 : 0);
    }
}

/* The device's chain, created on first sight; NULL when the table is full. */
static device *device_for(bridge *b, uint8_t id, int *fresh)
{
    *fresh = 0;
    if (b->slot_of[id] >= 0) return &b->dev[b->slot_of[id]];
    if (b->ndev >= QFB_MAX_DEVICES) return NULL;
    device *d = &b->dev[b->ndev];
    if (qf_chain_init(&d->chain, &b->config) != QF_OK) return NULL; /* checked at start */
    d->id = id;
    d->prev_run = -1;
    b->slot_of[id] = (int16_t)b->ndev++;
    *fresh = 1;
    return d;
}

/* What one frame is to its device's stream. A restart is recognised from
 * the first frame that shows it, by the first of:
 *   - the run id changed (the sender says it started over, wire.h);
 *   - the frame is behind and came from another sender socket (UDP: a new
 *     process or socket is a new connection);
 *   - it is more than QFB_REORDER_WINDOW behind;
 *   - it is behind but later in time (the count started over, the clock
 *     did not).
 * A frame behind by at most the window and earlier in time is late (stale),
 * as is one of the run before the last restart, at most the window behind
 * that run's last frame (reordered across the restart).
 * without a run id, a tracker that restarts within the window after its
 * start looks exactly like one (docs/wire-format.md). */
static seq_verdict seq_check(const device *d, const qf_wire_pose *in, uint64_t src)
{
    uint32_t step = in->seq - d->last_seq, behind = d->last_seq - in->seq; /* modulo 2^32 */
    uint8_t run = qf_wire_run_id(in);
    if (run != d->run) { /* a late frame of the previous run is no new restart */
        return (int)run == d->prev_run && d->prev_last_seq - in->seq <= QFB_REORDER_WINDOW
                   ? SEQ_STALE
                   : SEQ_RESTART_RUN_ID;
    }
    if (step == 0) return SEQ_DUPLICATE; /* also a frame resent through a new socket */
    if (step <= 0x80000000u) return SEQ_NEXT;
    if (src != d->src) return SEQ_RESTART_SOURCE;
    if (behind > QFB_REORDER_WINDOW) return SEQ_RESTART_SEQ;
    if (in->t_ns > d->last_t) return SEQ_RESTART_TIME;
    return SEQ_STALE; /* a little older than the last one: too late to use */
}

/* One input frame: sequence check, filter, emit. Returns -1 if the output
 * link went down. */
static int process(bridge *b, const qf_wire_pose *in, uint64_t src, int64_t t_read)
{
    b->frames_in++;
    int fresh;
    device *d = device_for(b, in->device, &fresh);
    if (!d) {
        b->devices_over++;
        return 0;
    }
    if (!fresh) {
        seq_verdict v = seq_check(d, in, src);
        if (v == SEQ_DUPLICATE) {
            b->duplicates++;
            return 0;
        }
        if (v == SEQ_STALE) {
            b->stale++;
            return 0;
        }
        if (v == SEQ_NEXT) {
            b->lost += (uint32_t)(in->seq - d->last_seq) - 1u;
        } else { /* the sender restarted: so does its chain */
            b->seq_restarts++;
            b->restarts_by[v]++;
            d->prev_run = d->run;
            d->prev_last_seq = d->last_seq;
            qf_chain_reset(&d->chain);
        }
    }
    d->last_seq = in->seq;
    d->last_t = in->t_ns;
    d->run = qf_wire_run_id(in);
    d->src = src;
    qf_sample s;
    qf_wire_to_sample(in, &s);
    qf_pose out;
    qf_status st = qf_chain_step(&d->chain, &s, &out);
    if (qf_status_is_error(st)) {
        b->filter_errors++;
        return 0;
    }
    if (qf_status_is_reject(st)) b->rejected++;
    qf_wire_pose w;
    qf_wire_from_output(&w, in->device, in->seq, in->t_ns, &out, st,
                        (in->flags & QF_WIRE_F_POSITION) != 0);
    int rc = qfl_write_pose(&b->out, &w);
    if (rc == 0) b->frames_out++;
    hist_add(&b->proc, (uint64_t)(qfl_now_ns() - t_read));
    return rc < 0 ? -1 : 0;
}

static void usage(FILE *f)
{
    fputs("usage: qf-bridge --in SPEC --out SPEC [--filter NAME [key=value ...]] [--config FILE]\n"
          "  --in   serial:PATH[,BAUD] | udp:[HOST:]PORT | file:CAPTURE | can:IFACE[,fd]\n"
          "         | usb:VID:PID (hex)\n"
          "  --out  serial:PATH[,BAUD] | udp:HOST:PORT | stdout (qf-replay CSV) | stdout:raw\n"
          "         | can:IFACE[,fd]   (CAN options: fd, base=N; default base 0x0F5)\n"
          "  --filter NAME [key=value ...]  filter family and chain settings (chain.h)\n"
          "  --config FILE          settings text (qf_config_parse), applied after --filter\n"
          "  --device N|all|auto    device printed by --out stdout (default auto, as in every\n"
          "                         tool: with --in file:, the first device that moves more\n"
          "                         than 5 deg in the first 512 records; else 0)\n"
          "  --KEY VALUE            any settings key, the same as KEY=VALUE (e.g. --predict 2)\n"
          "  --set KEY=VALUE        the same as KEY=VALUE\n"
          "  --version              print the version and exit\n"
          "Every option is also written NAME=VALUE or --NAME=VALUE ('-' and '_' alike).\n"
          "  --retry-max-ms MS      reconnect backoff cap (default 1000)\n"
          "  --help                 this text\n"
          "One filter chain per device id. Statistics to stderr on SIGUSR1 and at exit.\n"
          "Exit: 0 ok, 1 runtime error, 2 bad usage.\n",
          f);
}

static int read_text(const char *path, char *buf, size_t cap)
{
    FILE *f = fopen(path, "rb");
    if (!f) return -1;
    size_t n = fread(buf, 1, cap - 1, f);
    int bad = ferror(f) || (n == cap - 1 && fgetc(f) != EOF);
    fclose(f);
    buf[n] = '\0';
    return bad || strlen(buf) != n ? -1 : 0;
}

static int drain_input(bridge *b, int limit)
{
    qf_wire_pose p;
    for (int i = 0; limit <= 0 || i < limit; i++) {
        int r = qfl_read_pose(&b->in, &p);
        if (r != 1) return r;
        if (process(b, &p, b->in.src_key, qfl_now_ns()) != 0) {
            fprintf(stderr, "qf-bridge: output down: %s\n", b->out.err);
            qfl_down(&b->out, qfl_now_ns());
        }
    }
    return 1;
}

/* The settings syntax of every tool (port/common/tool_common.h): argv with
 * "--name=V" and "name=V" for the options below spelt "--name V" ('-' and
 * '_' alike), and "--name V" / "--name=V" for any other name spelt as the
 * settings word "name=V". Returns the new argc, -1 if too many words. */
static int normalize_args(int argc, char **argv, char **out, int cap, char *buf, size_t buf_cap)
{
    static const char *const opts[] = {"in", "out", "filter", "config", "device", "retry_max_ms"};
    size_t used = 0;
    int n = 0;
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        const int dashed = i > 0 && a[0] == '-' && a[1] == '-' && a[2] != '\0';
        const char *body = dashed ? a + 2 : (i > 0 && qft_setting_word(a)) ? a : NULL;
        const char *eq = body ? strchr(body, '=') : NULL;
        char nm[64];
        if (n + 2 > cap) return -1;
        if (!body || qft_canon(body, eq ? (size_t)(eq - body) : strlen(body), nm, sizeof nm)) {
            out[n++] = argv[i];
            continue;
        }
        int opt = 0;
        for (size_t k = 0; k < sizeof opts / sizeof opts[0]; k++)
            opt |= !strcmp(nm, opts[k]);
        const char *value = eq ? eq + 1 : NULL;
        if (!opt && dashed && (!strcmp(nm, "help") || !strcmp(nm, "version"))) {
            out[n++] = argv[i]; /* a flag */
            continue;
        }
        if (!opt && !value) {
            if (i + 1 >= argc) {
                out[n++] = argv[i]; /* "needs a value": reported as a bad argument */
                continue;
            }
            value = argv[++i];
        }
        const int set = !opt && !strcmp(nm, "set"); /* --set KEY=VALUE: the word itself */
        int w = opt   ? snprintf(buf + used, buf_cap - used, "--%s", nm)
                : set ? snprintf(buf + used, buf_cap - used, "%s", value ? value : "")
                      : snprintf(buf + used, buf_cap - used, "%s=%s", nm, value ? value : "");
        if (w < 0 || (size_t)w >= buf_cap - used) return -1;
        for (char *c = buf + used + 2; opt && *c; c++)
            *c = *c == '_' ? '-' : *c;
        for (char *c = buf + used; set && *c && *c != '='; c++)
            *c = *c == '-' ? '_' : *c;
        out[n++] = buf + used;
        used += (size_t)w + 1;
        if (opt && value) out[n++] = (char *)(uintptr_t)value;
    }
    return n;
}

int main(int argc, char **argv)
{
    static bridge b;
    static char config_text[CONFIG_MAX];
    static char kv_text[CONFIG_MAX];
    const char *in_spec = NULL, *out_spec = NULL, *filter = NULL, *config_path = NULL;
    const char *device_opt = "auto";
    long retry_max_ms = 1000;
    size_t kv_len = 0;
    kv_text[0] = '\0';
    static char *nargv[512];
    static char nbuf[CONFIG_MAX];
    argc =
        normalize_args(argc, argv, nargv, (int)(sizeof nargv / sizeof nargv[0]), nbuf, sizeof nbuf);
    if (argc < 0) {
        fprintf(stderr, "qf-bridge: too many arguments\n");
        return 2;
    }
    argv = nargv;

    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *next = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return 0;
        } else if (!strcmp(a, "--version")) {
            puts("qf-bridge (qfilter) " QFT_VERSION);
            return 0;
        } else if (!strcmp(a, "--in") && next) {
            in_spec = argv[++i];
        } else if (!strcmp(a, "--out") && next) {
            out_spec = argv[++i];
        } else if (!strcmp(a, "--filter") && next) {
            filter = argv[++i];
        } else if (!strcmp(a, "--config") && next) {
            config_path = argv[++i];
        } else if (!strcmp(a, "--device") && next) {
            device_opt = argv[++i];
        } else if (!strcmp(a, "--retry-max-ms") && next) {
            char *end;
            retry_max_ms = strtol(argv[++i], &end, 10);
            if (*end || retry_max_ms < 1 || retry_max_ms > 60000) {
                fprintf(stderr, "qf-bridge: --retry-max-ms must be 1..60000\n");
                return 2;
            }
        } else if (a[0] != '-' && strchr(a, '=')) {
            size_t n = strlen(a);
            if (kv_len + n + 2 > sizeof kv_text) {
                fprintf(stderr, "qf-bridge: too many settings\n");
                return 2;
            }
            memcpy(kv_text + kv_len, a, n);
            kv_len += n;
            kv_text[kv_len++] = ' ';
            kv_text[kv_len] = '\0';
        } else {
            fprintf(stderr, "qf-bridge: bad argument '%s' (see --help)\n", a);
            return 2;
        }
    }
    if (!in_spec || !out_spec) {
        usage(stderr);
        return 2;
    }

    /* settings: family defaults, then the --config text, then key=value */
    qf_family family = QF_FILTER_NONE;
    if (filter && qf_family_from_name(filter, &family) != QF_OK) {
        fprintf(stderr, "qf-bridge: unknown filter '%s'\n", filter);
        return 2;
    }
    qf_config_defaults(&b.config, family);
    size_t pos = 0;
    if (config_path) {
        if (read_text(config_path, config_text, sizeof config_text) != 0) {
            fprintf(stderr, "qf-bridge: cannot read %s\n", config_path);
            return 2;
        }
        if (qf_config_parse(&b.config, config_text, &pos) != QF_OK) {
            fprintf(stderr, "qf-bridge: %s: invalid setting at byte %zu\n", config_path, pos);
            return 2;
        }
        if (filter && b.config.family != family) {
            fprintf(stderr, "qf-bridge: --filter %s conflicts with %s\n", filter, config_path);
            return 2;
        }
    }
    if (qf_config_parse(&b.config, kv_text, &pos) != QF_OK) {
        fprintf(stderr,
                "qf-bridge: invalid setting '%.*s' for filter %s (chain keys: %s; keys of %s: %s; "
                "families: %s)\n",
                (int)strcspn(kv_text + pos, " "), kv_text + pos, qf_family_name(b.config.family),
                QFT_CHAIN_KEYS, qf_family_name(b.config.family),
                qft_family_keys(qf_family_name(b.config.family)), QFT_FAMILIES);
        return 2;
    }
    qf_status st = qf_chain_init(&b.dev[0].chain, &b.config);
    if (st != QF_OK) {
        fprintf(stderr, "qf-bridge: invalid settings for %s (%s)\n",
                qf_family_name(b.config.family), qf_status_str(st));
        return 2;
    }
    for (int i = 0; i < 256; i++)
        b.slot_of[i] = -1;

    if (qfl_parse(&b.in, in_spec, 0) != 0 || qfl_parse(&b.out, out_spec, 1) != 0) {
        fprintf(stderr, "qf-bridge: %s\n", b.in.err[0] ? b.in.err : b.out.err);
        return 2;
    }
    if (!strcmp(device_opt, "all")) {
        b.out.csv_device = -1;
    } else if (!strcmp(device_opt, "auto")) {
        /* the rule of every tool (tool_common.h) on a file input; a live
         * link has no capture to look ahead in: device 0 */
        static qfc_reader scan;
        static qfc_record rec;
        qft_motion m;
        memset(&m, 0, sizeof m);
        if (b.in.kind == QFL_FILE && qfc_open(&scan, b.in.path, QFC_AUTO) == 0) {
            while (m.records < QFT_MOVE_WINDOW && qfc_next(&scan, &rec) > 0)
                qft_motion_add(&m, &rec);
            qfc_close(&scan);
        }
        b.out.csv_device = qft_motion_device(&m);
    } else {
        char *end;
        long d = strtol(device_opt, &end, 10);
        if (end == device_opt || *end || d < 0 || d > 255) {
            fprintf(stderr, "qf-bridge: --device must be 0..255, all or auto\n");
            return 2;
        }
        b.out.csv_device = (int)d;
    }
    b.in.backoff_max_ns = b.out.backoff_max_ns = (int64_t)retry_max_ms * 1000000;

    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sigemptyset(&sa.sa_mask);
    sa.sa_handler = on_stop;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sa.sa_handler = on_usr1;
    sigaction(SIGUSR1, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);

    static char out_buf[1 << 16];
    setvbuf(stdout, out_buf, _IOFBF, sizeof out_buf);
    /* A file input that cannot be read is fatal; a serial port may appear later. */
    if (qfl_open(&b.in) != 0) {
        if (b.in.kind == QFL_FILE) {
            fprintf(stderr, "qf-bridge: %s\n", b.in.err);
            return 1;
        }
        fprintf(stderr, "qf-bridge: input not ready (%s), retrying\n", b.in.err);
        qfl_down(&b.in, qfl_now_ns());
    } else {
        fprintf(stderr, "qf-bridge: input up %s\n", in_spec);
    }
    if (qfl_open(&b.out) != 0) {
        fprintf(stderr, "qf-bridge: output not ready (%s), retrying\n", b.out.err);
        qfl_down(&b.out, qfl_now_ns());
    }

    int rc = 0;
    while (!stop_requested) {
        int64_t now = qfl_now_ns();
        if (!b.in.is_up && qfl_retry(&b.in, now))
            fprintf(stderr, "qf-bridge: input up %s (reconnected)\n", in_spec);
        if (!b.out.is_up && qfl_retry(&b.out, now))
            fprintf(stderr, "qf-bridge: output up %s (reconnected)\n", out_spec);
        if (stats_requested) {
            stats_requested = 0;
            print_stats(&b);
        }
        /* A capture has no deadline: rather than drop output the port does not
         * take yet, stop reading until the queue drains (back-pressure). */
        int file_in = b.in.kind == QFL_FILE && b.in.is_up &&
                      !(b.out.is_up && qfl_pending(&b.out) > QFL_OUT_BUF / 2);
        if (file_in) {
            int r = drain_input(&b, FILE_BATCH);
            if (r == -2) break; /* end of the capture */
            if (r == -1) {
                fprintf(stderr, "qf-bridge: %s\n", b.in.err);
                rc = 1;
                break;
            }
        }
        struct pollfd pfd[2];
        int nfd = 0, in_ix = -1, out_ix = -1;
        if (qfl_poll_fd(&b.in) >= 0) {
            pfd[nfd].fd = qfl_poll_fd(&b.in);
            pfd[nfd].events = POLLIN;
            in_ix = nfd++;
        }
        if (qfl_poll_fd(&b.out) >= 0 && qfl_pending(&b.out)) {
            pfd[nfd].fd = qfl_poll_fd(&b.out);
            pfd[nfd].events = POLLOUT;
            out_ix = nfd++;
        }
        int timeout = file_in ? 0 : 50; /* ms: bounds the retry and signal latency */
        int n = poll(pfd, (nfds_t)nfd, timeout);
        if (n < 0 && errno != EINTR) {
            perror("qf-bridge: poll");
            rc = 1;
            break;
        }
        if (n <= 0) {
            if (!file_in) qfl_flush(&b.out); /* idle: push buffered CSV */
            continue;
        }
        if (in_ix >= 0 && pfd[in_ix].revents) {
            int r = drain_input(&b, 0);
            if (r == -1) {
                fprintf(stderr, "qf-bridge: input down: %s\n", b.in.err);
                qfl_down(&b.in, qfl_now_ns());
            }
            qfl_flush(&b.out);
        }
        if (out_ix >= 0 && (pfd[out_ix].revents & (POLLOUT | POLLERR | POLLHUP))) {
            if (qfl_flush(&b.out) != 0) {
                fprintf(stderr, "qf-bridge: output down: %s\n", b.out.err);
                qfl_down(&b.out, qfl_now_ns());
            }
        }
    }
    /* hand the queued output to the port before closing it (bounded wait) */
    for (int64_t until = qfl_now_ns() + 2000000000LL;
         b.out.is_up && qfl_pending(&b.out) && qfl_now_ns() < until;) {
        struct pollfd po = {qfl_poll_fd(&b.out), POLLOUT, 0};
        if (poll(&po, 1, 50) > 0 && qfl_flush(&b.out) != 0) break;
    }
    qfl_flush(&b.out);
    if (b.out.csv && !b.out.csv_started) qfo_csv_header(b.out.csv, 0); /* as qf-replay does */
    qfl_close(&b.in);
    qfl_close(&b.out);
    print_stats(&b);
    return rc;
}
