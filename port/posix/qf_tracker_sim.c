/* SPDX-License-Identifier: MIT */
/*
 * qf-tracker-sim: plays a capture as a tracker would send it, in the wire
 * format of docs/wire-format.md (COBS-framed pose frames).
 *
 *   qf-tracker-sim [options] CAPTURE
 *     --out serial:PATH[,BAUD] | udp:HOST:PORT | stdout   (raw wire bytes)
 *           | can:IFACE[,fd]       (SocketCAN: 6 classic fragments or 1 FD frame)
 *           | usbgadget:FFS_DIR    (USB device side through FunctionFS: one
 *                                  bulk IN transfer per frame, ffs_gadget.h)
 *     --rate realtime|max|HZ   the capture's own pace, as fast as possible,
 *                              or HZ records per second
 *     --bit-errors P           flip one random bit of a byte, per byte
 *     --drop-bytes P           drop a byte, per byte
 *     --duplicate P            send a frame twice, per frame
 *     --reorder P              send a frame after the next one, per frame
 *     --seed N                 fault generator seed (default 1)
 *     --fault-log FILE         one line per fault: damaged|duplicated|reordered DEV SEQ
 *     --run-id N               the run id in every frame (wire.h): 1..255, or 0 to
 *                              send none (a sender that predates it); default a
 *                              random 1..255 per start, as a tracker's boot would
 *   CAN only (faults per CAN frame, within one record's frames):
 *     --interleave             fragments of a record's devices alternate
 *                              (d0 f0, d1 f0, d0 f1, ...) instead of pose by pose
 *     --drop-fragments P       lose a CAN frame (logged "lost DEV SEQ")
 *     --duplicate P, --reorder P  a CAN frame twice / after the next one
 *     --bus-errors P           per record, an error frame (bus error, or
 *                              every third one bus-off), logged "bus_error"
 *   USB gadget only:
 *     --unplug-at N --udc FILE [--unplug-ms MS]
 *                              before record N, unplug the device (write an
 *                              empty line to the gadget's UDC file), wait MS
 *                              (default 500), plug it back in (write the UDC
 *                              name back) and carry on once the host has
 *                              configured it again: nothing is lost
 *     --usb-batch N            N frames per bulk IN transfer (default 1)
 *     --usb-no-pad             send transfers that are an exact multiple of
 *                              the packet size as they are, without the
 *                              padding of port/wire/usb.h: the receiver then
 *                              waits for a ZLP that never comes (the tests'
 *                              negative control; never for real use)
 *
 * Device d of a capture record is device id d; its sequence number is the
 * record index. Every frame has the valid flag set (a capture has no
 * tracking-lost field: a dropout is a NaN quaternion, sent as it is, which
 * the bridge's guard rejects exactly as qf-replay's does), and the position
 * flag when the capture has positions. A frame counts as damaged when one of
 * its bytes was flipped or dropped; a damaged delimiter also damages the
 * next frame (the two merge at the receiver). Exit: 0 ok, 1 error, 2 usage.
 */
#define _DEFAULT_SOURCE
#include <errno.h>
#include <inttypes.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <linux/can/error.h>

#include "ffs_gadget.h"
#include "link.h"

static volatile sig_atomic_t stop_requested;
static void on_stop(int sig)
{
    (void)sig;
    stop_requested = 1;
}

typedef struct fault_rng {
    uint64_t s;
} fault_rng;

/* xorshift64*, uniform in [0, 1) */
static double rng_uniform(fault_rng *r)
{
    r->s ^= r->s >> 12;
    r->s ^= r->s << 25;
    r->s ^= r->s >> 27;
    return (double)((r->s * 2685821657736338717ull) >> 11) / 9007199254740992.0;
}

typedef struct sim {
    qfl_link out;
    int fd;
    double p_bit, p_drop, p_dup, p_reorder;
    fault_rng rng;
    FILE *fault_log;
    int damage_next; /* the previous frame's delimiter was damaged */
    uint64_t frames, damaged, duplicated, reordered, bytes;
    /* a frame held back by --reorder */
    int held;
    qf_wire_pose held_pose;
    /* CAN */
    int interleave;
    double p_lose_frag, p_bus_error;
    uint64_t can_frames, can_lost, bus_errors;
    /* USB gadget */
    int gadget_on;
    qfg_gadget gadget;
    uint64_t unplugs;
    long usb_batch;
    uint8_t batch[QFG_TRANSFER_MAX];
    size_t batch_len;
    long batch_frames;
} sim;

/* The frames gathered for one bulk IN transfer go out. */
static int flush_batch(sim *s)
{
    if (!s->gadget_on || s->batch_len == 0) return 0;
    int rc = qfg_write(&s->gadget, s->batch, s->batch_len, &stop_requested);
    if (rc != 0) fprintf(stderr, "qf-tracker-sim: %s\n", s->gadget.err);
    s->bytes += rc == 0 ? s->batch_len : 0;
    s->batch_len = 0;
    s->batch_frames = 0;
    return rc;
}

static int write_all(sim *s, const uint8_t *b, size_t n)
{
    if (s->gadget_on) {
        if (s->batch_len + n > sizeof s->batch && flush_batch(s) != 0) return -1;
        memcpy(s->batch + s->batch_len, b, n);
        s->batch_len += n;
        return ++s->batch_frames >= s->usb_batch ? flush_batch(s) : 0;
    }
    if (s->out.kind == QFL_UDP) {
        if (send(s->fd, b, n, 0) < 0 && errno != ECONNREFUSED) {
            perror("qf-tracker-sim: send");
            return -1;
        }
        s->bytes += n;
        return 0;
    }
    size_t off = 0;
    while (off < n && !stop_requested) {
        ssize_t w = write(s->fd, b + off, n - off);
        if (w > 0) {
            off += (size_t)w;
            continue;
        }
        if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) {
            struct pollfd p = {s->fd, POLLOUT, 0};
            poll(&p, 1, 100);
            continue;
        }
        perror("qf-tracker-sim: write");
        return -1;
    }
    s->bytes += off;
    return 0;
}

static void log_fault(sim *s, const char *what, const qf_wire_pose *p)
{
    if (s->fault_log)
        fprintf(s->fault_log, "%s %u %" PRIu32 "\n", what, (unsigned)p->device, p->seq);
}

/* Encode, damage as asked, send. */
static int send_frame(sim *s, const qf_wire_pose *p)
{
    uint8_t clean[QF_WIRE_SERIAL_MAX], dirty[QF_WIRE_SERIAL_MAX];
    size_t n = qf_wire_encode_serial(p, clean, sizeof clean), m = 0;
    int damaged = s->damage_next, delim_damaged = 0;
    for (size_t i = 0; i < n; i++) {
        uint8_t b = clean[i];
        int hit = 0;
        if (s->p_drop > 0 && rng_uniform(&s->rng) < s->p_drop) {
            hit = 1;
        } else {
            if (s->p_bit > 0 && rng_uniform(&s->rng) < s->p_bit) {
                b ^= (uint8_t)(1u << (unsigned)(rng_uniform(&s->rng) * 8));
                hit = 1;
            }
            dirty[m++] = b;
        }
        if (hit && i + 1 == n)
            delim_damaged = 1;
        else if (hit)
            damaged = 1;
    }
    s->damage_next = delim_damaged;
    if (damaged || delim_damaged) {
        s->damaged++;
        log_fault(s, "damaged", p);
    }
    s->frames++;
    if (write_all(s, dirty, m) != 0) return -1;
    if (s->p_dup > 0 && rng_uniform(&s->rng) < s->p_dup) {
        s->duplicated++;
        log_fault(s, "duplicated", p);
        if (write_all(s, dirty, m) != 0) return -1;
    }
    return 0;
}

static int emit(sim *s, const qf_wire_pose *p)
{
    if (s->held) {
        s->held = 0;
        if (send_frame(s, p) != 0) return -1;
        return send_frame(s, &s->held_pose);
    }
    if (s->p_reorder > 0 && rng_uniform(&s->rng) < s->p_reorder) {
        s->held = 1;
        s->held_pose = *p;
        s->reordered++;
        log_fault(s, "reordered", p);
        return 0;
    }
    return send_frame(s, p);
}

/* One CAN frame out, waiting while the interface queue is full. */
static int can_put(sim *s, const qf_can_frame *f)
{
    for (;;) {
        int r = qfl_can_send(&s->out, f);
        if (r == 0 || r == 2) {
            s->can_frames += r == 0;
            return 0;
        }
        if (r < 0 || stop_requested) {
            fprintf(stderr, "qf-tracker-sim: %s\n", s->out.err);
            return -1;
        }
        struct pollfd p = {s->out.fd, POLLOUT, 0};
        poll(&p, 1, 10);
    }
}

static void log_can(sim *s, const char *what, const qf_can_frame *f)
{
    if (s->fault_log)
        fprintf(s->fault_log, "%s %u %u\n", what, (unsigned)((f->id >> 11) & 0xFFu),
                (unsigned)((f->id >> 3) & 0xFFu));
}

/* All devices of one record as CAN frames, faults applied within the
 * record (so a reordered fragment still precedes the next pose of its
 * device, which would otherwise abandon it by design: can.h). */
static int emit_can_record(sim *s, const qf_wire_pose *p, int ndev)
{
    enum { MAXF = QFC_MAX_DEVICES * QF_CAN_FRAGMENTS };
    qf_can_frame per_dev[QFC_MAX_DEVICES][QF_CAN_FRAGMENTS], batch[MAXF];
    size_t nper = 0, n = 0;
    for (int d = 0; d < ndev; d++) {
        if (s->out.can_fd) {
            nper = qf_can_encode_fd(&p[d], s->out.can_base, &per_dev[d][0]) == QF_WIRE_OK ? 1 : 0;
        } else {
            nper = qf_can_fragment(&p[d], s->out.can_base, per_dev[d], QF_CAN_FRAGMENTS);
        }
        if (nper == 0) return -1;
        s->frames++;
    }
    if (s->interleave) {
        for (size_t k = 0; k < nper; k++)
            for (int d = 0; d < ndev; d++)
                batch[n++] = per_dev[d][k];
    } else {
        for (int d = 0; d < ndev; d++)
            for (size_t k = 0; k < nper; k++)
                batch[n++] = per_dev[d][k];
    }
    if (s->p_bus_error > 0 && rng_uniform(&s->rng) < s->p_bus_error) {
        uint32_t cls = s->bus_errors % 3 == 2 ? CAN_ERR_BUSOFF : (CAN_ERR_PROT | CAN_ERR_BUSERROR);
        s->bus_errors++;
        if (s->fault_log) fprintf(s->fault_log, "bus_error %u %" PRIu32 "\n", 0u, p[0].seq);
        int r;
        while ((r = qfl_can_send_error(&s->out, cls)) == 1 && !stop_requested) {
            struct pollfd pf = {s->out.fd, POLLOUT, 0};
            poll(&pf, 1, 10);
        }
        if (r < 0) return -1;
    }
    for (size_t i = 0; i < n; i++) {
        if (s->p_reorder > 0 && i + 1 < n && rng_uniform(&s->rng) < s->p_reorder) {
            qf_can_frame t = batch[i];
            batch[i] = batch[i + 1];
            batch[i + 1] = t;
            s->reordered++;
            log_can(s, "reordered", &batch[i + 1]);
        }
        if (s->p_lose_frag > 0 && rng_uniform(&s->rng) < s->p_lose_frag) {
            s->can_lost++;
            log_can(s, "lost", &batch[i]);
            continue;
        }
        if (can_put(s, &batch[i]) != 0) return -1;
        if (s->p_dup > 0 && rng_uniform(&s->rng) < s->p_dup) {
            s->duplicated++;
            log_can(s, "duplicated", &batch[i]);
            if (can_put(s, &batch[i]) != 0) return -1;
        }
    }
    return 0;
}

/* Unplug and re-plug through the gadget's UDC file (configfs). */
static int unplug_replug(sim *s, const char *udc_path, long ms)
{
    char name[128];
    FILE *f = fopen(udc_path, "r");
    if (!f || !fgets(name, sizeof name, f) || name[0] == '\n') {
        if (f) fclose(f);
        fprintf(stderr, "qf-tracker-sim: %s: no UDC bound\n", udc_path);
        return -1;
    }
    fclose(f);
    if (flush_batch(s) != 0) return -1;
    if (!(f = fopen(udc_path, "w")) || fputs("\n", f) == EOF || fclose(f) != 0) {
        perror(udc_path);
        return -1;
    }
    s->unplugs++;
    if (s->fault_log) fprintf(s->fault_log, "unplugged %ld ms\n", ms);
    struct timespec ts = {(time_t)(ms / 1000), (ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
    if (!(f = fopen(udc_path, "w")) || fputs(name, f) == EOF || fclose(f) != 0) {
        perror(udc_path);
        return -1;
    }
    return 0;
}

/* A run id 1..255 for this start (wire.h): from the kernel's random
 * source, else from the clock and the pid. Two starts share one with
 * probability 1/255; the bridge then falls back on the sequence numbers. */
static long random_run_id(void)
{
    uint8_t r = 0;
    FILE *f = fopen("/dev/urandom", "rb");
    size_t got = f ? fread(&r, 1, 1, f) : 0;
    if (f) fclose(f);
    if (got != 1) r = (uint8_t)(qfl_now_ns() ^ (int64_t)getpid());
    return 1 + (long)(r % 255u);
}

static void usage(FILE *f)
{
    fputs("usage: qf-tracker-sim [options] CAPTURE\n"
          "  --out serial:PATH[,BAUD] | udp:HOST:PORT | stdout   (default stdout, raw bytes)\n"
          "        | can:IFACE[,fd][,base=N] | usbgadget:FFS_DIR\n"
          "  --rate realtime|max|HZ     pace of the capture, as fast as possible (default),\n"
          "                             or HZ records per second\n"
          "  --bit-errors P  --drop-bytes P   per-byte fault probabilities\n"
          "  --duplicate P   --reorder P      per-frame fault probabilities\n"
          "  --seed N                   fault generator seed (default 1)\n"
          "  --fault-log FILE           one line per fault: damaged|duplicated|reordered DEV SEQ\n"
          "  --run-id N                 run id in the frames, 0..255 (0: none; default random "
          "1..255)\n"
          "  CAN: --interleave  --drop-fragments P  --bus-errors P (per CAN frame / record)\n"
          "  USB gadget: --unplug-at N --udc FILE [--unplug-ms MS] --usb-batch N --usb-no-pad\n",
          f);
}

static int parse_prob(const char *v, double *p)
{
    char *end;
    *p = strtod(v, &end);
    return *end || !(*p >= 0.0 && *p <= 1.0) ? -1 : 0;
}

int main(int argc, char **argv)
{
    static sim s;
    static qfc_reader reader;
    const char *capture = NULL, *out_spec = "stdout", *log_path = NULL;
    int realtime = 0;
    double rate_hz = 0;
    long unplug_at = -1, unplug_ms = 500;
    const char *udc_path = NULL;
    int usb_no_pad = 0;
    long run_id = -1; /* -1: random */
    s.usb_batch = 1;
    uint64_t seed = 1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        int bad = 0;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return 0;
        } else if (a[0] != '-' || !strcmp(a, "-")) {
            capture = a;
            continue;
        } else if (!v) {
            bad = 1;
        } else if (!strcmp(a, "--out")) {
            out_spec = v;
        } else if (!strcmp(a, "--interleave")) {
            s.interleave = 1;
            continue;
        } else if (!strcmp(a, "--rate")) {
            realtime = !strcmp(v, "realtime");
            if (!realtime && strcmp(v, "max") != 0) {
                char *end;
                rate_hz = strtod(v, &end);
                bad = *end || !(rate_hz > 0 && rate_hz <= 1e6);
            }
        } else if (!strcmp(a, "--unplug-at") || !strcmp(a, "--unplug-ms")) {
            char *end;
            long x = strtol(v, &end, 10);
            bad = *end || x < 0;
            if (a[9] == 'a')
                unplug_at = x;
            else
                unplug_ms = x;
        } else if (!strcmp(a, "--usb-no-pad")) {
            usb_no_pad = 1;
            continue;
        } else if (!strcmp(a, "--usb-batch")) {
            char *end;
            s.usb_batch = strtol(v, &end, 10);
            bad = *end || s.usb_batch < 1 || s.usb_batch > 320;
        } else if (!strcmp(a, "--udc")) {
            udc_path = v;
        } else if (!strcmp(a, "--drop-fragments")) {
            bad = parse_prob(v, &s.p_lose_frag);
        } else if (!strcmp(a, "--bus-errors")) {
            bad = parse_prob(v, &s.p_bus_error);
        } else if (!strcmp(a, "--bit-errors")) {
            bad = parse_prob(v, &s.p_bit);
        } else if (!strcmp(a, "--drop-bytes")) {
            bad = parse_prob(v, &s.p_drop);
        } else if (!strcmp(a, "--duplicate")) {
            bad = parse_prob(v, &s.p_dup);
        } else if (!strcmp(a, "--reorder")) {
            bad = parse_prob(v, &s.p_reorder);
        } else if (!strcmp(a, "--seed")) {
            char *end;
            seed = strtoull(v, &end, 10);
            bad = *end != '\0';
        } else if (!strcmp(a, "--run-id")) {
            char *end;
            run_id = strtol(v, &end, 10);
            bad = end == v || *end || run_id < 0 || run_id > 255;
        } else if (!strcmp(a, "--fault-log")) {
            log_path = v;
        } else {
            bad = 1;
        }
        if (bad) {
            fprintf(stderr, "qf-tracker-sim: bad option %s %s (see --help)\n", a, v ? v : "");
            return 2;
        }
        i++;
    }
    if (!capture) {
        usage(stderr);
        return 2;
    }
    /* the seed through one splitmix64 step: never the all-zero xorshift state */
    uint64_t z = seed + 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    s.rng.s = (z ^ (z >> 31)) | 1u;
    if (run_id < 0) run_id = random_run_id();
    if (unplug_at >= 0 && (!udc_path || strncmp(out_spec, "usbgadget:", 10) != 0)) {
        fprintf(stderr, "qf-tracker-sim: --unplug-at needs --out usbgadget: and --udc\n");
        return 2;
    }
    if (!strncmp(out_spec, "usbgadget:", 10)) {
        if (qfg_open(&s.gadget, out_spec + 10) != 0) {
            fprintf(stderr, "qf-tracker-sim: %s\n", s.gadget.err);
            return 1;
        }
        s.gadget_on = 1;
        s.gadget.pad = !usb_no_pad;
        s.out.kind = QFL_STDOUT; /* no qfl link: bytes go through the gadget */
        s.fd = -1;
    } else if (qfl_parse(&s.out, out_spec, 1) != 0 || s.out.kind == QFL_FILE) {
        fprintf(stderr, "qf-tracker-sim: %s\n", s.out.err);
        return 2;
    } else if (s.out.kind == QFL_STDOUT) {
        s.fd = STDOUT_FILENO;
    } else {
        if (qfl_open(&s.out) != 0) {
            fprintf(stderr, "qf-tracker-sim: %s\n", s.out.err);
            return 1;
        }
        s.fd = s.out.fd;
    }
    if (log_path && !(s.fault_log = fopen(log_path, "w"))) {
        perror(log_path);
        return 1;
    }
    if (qfc_open(&reader, capture, QFC_AUTO) != 0) {
        fprintf(stderr, "qf-tracker-sim: %s\n", qfc_error(&reader));
        return 1;
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);

    int rc = 0;
    const uint8_t delimiter = 0; /* start the receiver on a clean frame */
    int can = s.out.kind == QFL_CAN;
    /* (a gadget's host starts clean at attach; its batches stay whole frames) */
    if (s.out.kind != QFL_UDP && !can && !s.gadget_on && write_all(&s, &delimiter, 1) != 0) rc = 1;
    qfc_record rec;
    int64_t t_first = 0, wall_first = qfl_now_ns();
    uint32_t index = 0;
    int got;
    while (!rc && !stop_requested && (got = qfc_next(&reader, &rec)) != 0) {
        if (got < 0) {
            fprintf(stderr, "qf-tracker-sim: %s\n", qfc_error(&reader));
            rc = 1;
            break;
        }
        if (index == 0) t_first = rec.t_ns;
        if ((long)index == unplug_at && unplug_replug(&s, udc_path, unplug_ms) != 0) {
            rc = 1;
            break;
        }
        if (realtime && rec.t_ns > t_first) {
            int64_t due = wall_first + (rec.t_ns - t_first);
            struct timespec ts = {(time_t)(due / 1000000000LL), (long)(due % 1000000000LL)};
            while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR &&
                   !stop_requested) {}
        } else if (rate_hz > 0) {
            int64_t due = wall_first + (int64_t)((double)index * 1e9 / rate_hz);
            struct timespec ts = {(time_t)(due / 1000000000LL), (long)(due % 1000000000LL)};
            while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR &&
                   !stop_requested) {}
        }
        qf_wire_pose p[QFC_MAX_DEVICES];
        for (int d = 0; d < rec.ndev; d++) {
            memset(&p[d], 0, sizeof p[d]);
            p[d].device = (uint8_t)d;
            p[d].flags = QF_WIRE_F_VALID;
            if (rec.dev[d].has_p) {
                p[d].flags |= QF_WIRE_F_POSITION;
                p[d].p = rec.dev[d].p;
            }
            p[d].status = (uint8_t)run_id;
            p[d].seq = index;
            p[d].t_ns = rec.t_ns;
            p[d].q = rec.dev[d].q;
        }
        if (can) {
            if (emit_can_record(&s, p, rec.ndev) != 0) rc = 1;
        } else {
            for (int d = 0; d < rec.ndev && !rc; d++)
                if (emit(&s, &p[d]) != 0) rc = 1;
        }
        index++;
    }
    if (!rc && !can && s.held && send_frame(&s, &s.held_pose) != 0)
        rc = 1; /* nothing came after it */
    if (!rc && flush_batch(&s) != 0) rc = 1;
    qfc_close(&reader);
    if (s.fault_log) fclose(s.fault_log);
    fprintf(stderr,
            "qf-tracker-sim: run_id=%ld frames=%" PRIu64 " damaged=%" PRIu64 " duplicated=%" PRIu64
            " reordered=%" PRIu64 " bytes=%" PRIu64 " can_frames=%" PRIu64 " can_lost=%" PRIu64
            " bus_errors=%" PRIu64 " unplugs=%" PRIu64 " usb_enables=%" PRIu64
            " usb_resent=%" PRIu64 " usb_padded=%" PRIu64 "\n",
            run_id, s.frames, s.damaged, s.duplicated, s.reordered, s.bytes, s.can_frames,
            s.can_lost, s.bus_errors, s.unplugs, s.gadget.enables, s.gadget.resent,
            s.gadget.padded);
    if (s.gadget_on) qfg_close(&s.gadget);
    if (s.out.kind != QFL_STDOUT) qfl_close(&s.out);
    return rc;
}
