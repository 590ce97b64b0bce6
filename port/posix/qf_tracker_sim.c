/*
 * qf-tracker-sim: plays a capture as a tracker would send it, in the wire
 * format of docs/wire-format.md (COBS-framed pose frames).
 *
 *   qf-tracker-sim [options] CAPTURE
 *     --out serial:PATH[,BAUD] | udp:HOST:PORT | stdout   (raw wire bytes)
 *     --rate realtime|max      the capture's own pace, or as fast as possible
 *     --bit-errors P           flip one random bit of a byte, per byte
 *     --drop-bytes P           drop a byte, per byte
 *     --duplicate P            send a frame twice, per frame
 *     --reorder P              send a frame after the next one, per frame
 *     --seed N                 fault generator seed (default 1)
 *     --fault-log FILE         one line per fault: damaged|duplicated|reordered DEV SEQ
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
} sim;

static int write_all(sim *s, const uint8_t *b, size_t n)
{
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

static void usage(FILE *f)
{
    fputs("usage: qf-tracker-sim [options] CAPTURE\n"
          "  --out serial:PATH[,BAUD] | udp:HOST:PORT | stdout   (default stdout, raw bytes)\n"
          "  --rate realtime|max        pace of the capture or as fast as possible (default max)\n"
          "  --bit-errors P  --drop-bytes P   per-byte fault probabilities\n"
          "  --duplicate P   --reorder P      per-frame fault probabilities\n"
          "  --seed N                   fault generator seed (default 1)\n"
          "  --fault-log FILE           one line per fault: damaged|duplicated|reordered DEV SEQ\n",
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
        } else if (!strcmp(a, "--rate")) {
            realtime = !strcmp(v, "realtime");
            bad = !realtime && strcmp(v, "max") != 0;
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
    if (qfl_parse(&s.out, out_spec, 1) != 0 || s.out.kind == QFL_FILE) {
        fprintf(stderr, "qf-tracker-sim: %s\n", s.out.err);
        return 2;
    }
    if (s.out.kind == QFL_STDOUT) {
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
    if (s.out.kind != QFL_UDP && write_all(&s, &delimiter, 1) != 0) rc = 1;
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
        if (realtime && rec.t_ns > t_first) {
            int64_t due = wall_first + (rec.t_ns - t_first);
            struct timespec ts = {(time_t)(due / 1000000000LL), (long)(due % 1000000000LL)};
            while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR &&
                   !stop_requested) {}
        }
        for (int d = 0; d < rec.ndev && !rc; d++) {
            qf_wire_pose p;
            memset(&p, 0, sizeof p);
            p.device = (uint8_t)d;
            p.flags = QF_WIRE_F_VALID;
            if (rec.dev[d].has_p) {
                p.flags |= QF_WIRE_F_POSITION;
                p.p = rec.dev[d].p;
            }
            p.seq = index;
            p.t_ns = rec.t_ns;
            p.q = rec.dev[d].q;
            if (emit(&s, &p) != 0) rc = 1;
        }
        index++;
    }
    if (!rc && s.held && send_frame(&s, &s.held_pose) != 0) rc = 1; /* nothing came after it */
    qfc_close(&reader);
    if (s.fault_log) fclose(s.fault_log);
    fprintf(stderr,
            "qf-tracker-sim: frames=%" PRIu64 " damaged=%" PRIu64 " duplicated=%" PRIu64
            " reordered=%" PRIu64 " bytes=%" PRIu64 "\n",
            s.frames, s.damaged, s.duplicated, s.reordered, s.bytes);
    if (s.out.kind != QFL_STDOUT) qfl_close(&s.out);
    return rc;
}
