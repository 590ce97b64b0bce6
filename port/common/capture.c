/* SPDX-License-Identifier: MIT */
/* Capture reader and PSS writer; formats and rules in capture.h. */
#include "capture.h"

#include <float.h>
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#define NUM_TOKEN_MAX 64 /* longest number token copied for strtod */

static int fail(qfc_reader *r, long line, const char *fmt, ...)
{
    char msg[384];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (line > 0)
        snprintf(r->err, sizeof r->err, "%s:%ld: %s", r->name, line, msg);
    else
        snprintf(r->err, sizeof r->err, "%s: %s", r->name, msg);
    r->failed = 1;
    return -1;
}

static void reader_init(qfc_reader *r, qfc_format fmt, const char *name)
{
    memset(r, 0, sizeof *r);
    r->format = fmt;
    snprintf(r->name, sizeof r->name, "%s", name);
    for (int i = 0; i < 8; i++)
        r->csv_col[i] = -1;
    qf_can_reasm_init(&r->can, QF_CAN_DEFAULT_BASE);
}

static int check_format(qfc_reader *r, qfc_format fmt)
{
    if (fmt == QFC_AUTO || fmt == QFC_PSS || fmt == QFC_CSV || fmt == QFC_CANDUMP) return 0;
    return fail(r, 0, "unknown capture format %d", (int)fmt);
}

int qfc_open(qfc_reader *r, const char *path, qfc_format fmt)
{
    if (!r) return -1;
    reader_init(r, fmt, path ? path : "(null)");
    if (!path) return fail(r, 0, "no path");
    if (check_format(r, fmt) != 0) return -1;
    if (strcmp(path, "-") == 0) {
        snprintf(r->name, sizeof r->name, "<stdin>");
        r->file = stdin;
        return 0;
    }
    r->file = fopen(path, "rb");
    if (!r->file) return fail(r, 0, "cannot open");
    r->close_file = 1;
    return 0;
}

int qfc_open_mem(qfc_reader *r, const void *data, size_t len, qfc_format fmt, const char *name)
{
    if (!r) return -1;
    reader_init(r, fmt, name ? name : "<memory>");
    if (check_format(r, fmt) != 0) return -1;
    if (!data && len) return fail(r, 0, "no data");
    r->mem = (const unsigned char *)data;
    r->mem_len = len;
    return 0;
}

void qfc_close(qfc_reader *r)
{
    if (!r) return;
    if (r->close_file && r->file) fclose(r->file);
    r->file = NULL;
    r->close_file = 0;
}

const char *qfc_error(const qfc_reader *r) { return r ? r->err : "no reader"; }

/* ---- lines ----------------------------------------------------------- */

static size_t fill(qfc_reader *r, char *dst, size_t cap)
{
    if (r->file) return fread(dst, 1, cap, r->file);
    size_t n = r->mem_len - r->mem_pos;
    if (n > cap) n = cap;
    if (n) memcpy(dst, r->mem + r->mem_pos, n);
    r->mem_pos += n;
    return n;
}

/* Terminates and cleans the line s of length len (already NUL-terminated at
 * len): strips a trailing '\r', rejects embedded NUL bytes. */
static int finish_line(qfc_reader *r, char *s, size_t len)
{
    if (strlen(s) != len) return fail(r, r->line, "NUL byte in line");
    if (len && s[len - 1] == '\r') s[len - 1] = '\0';
    return 0;
}

/* 1: *line is the next line (NUL-terminated, no newline); 0: end; -1: error. */
static int next_line(qfc_reader *r, char **line)
{
    for (;;) {
        char *s = r->buf + r->beg;
        size_t n = r->end - r->beg;
        char *nl = n ? (char *)memchr(s, '\n', n) : NULL;
        if (nl) {
            size_t len = (size_t)(nl - s);
            r->line++;
            if (len >= QFC_LINE_MAX)
                return fail(r, r->line, "line longer than %d bytes", QFC_LINE_MAX - 1);
            *nl = '\0';
            r->beg += len + 1;
            if (finish_line(r, s, len) != 0) return -1;
            *line = s;
            return 1;
        }
        if (n >= QFC_LINE_MAX)
            return fail(r, r->line + 1, "line longer than %d bytes", QFC_LINE_MAX - 1);
        if (r->eof) {
            if (n == 0) return 0;
            r->line++;
            s[n] = '\0'; /* room: n < QFC_LINE_MAX < QFC_BUF_SIZE */
            r->beg = r->end;
            if (finish_line(r, s, n) != 0) return -1;
            *line = s;
            return 1;
        }
        memmove(r->buf, s, n);
        r->beg = 0;
        r->end = n;
        size_t got = fill(r, r->buf + n, QFC_BUF_SIZE - 1 - n); /* keep a byte for the NUL */
        if (got == 0) {
            if (r->file && ferror(r->file)) return fail(r, r->line + 1, "read error");
            r->eof = 1;
        }
        r->end += got;
    }
}

/* ---- numbers ------------------------------------------------------------ */

static int is_ws(char c) { return c == ' ' || c == '\t'; }

static const char *skip_ws(const char *s)
{
    while (is_ws(*s))
        s++;
    return s;
}

static int lower(char c) { return (c >= 'A' && c <= 'Z') ? c - 'A' + 'a' : c; }

static int ieq(const char *a, const char *b, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (lower(a[i]) != b[i]) return 0;
    return b[n] == '\0';
}

static int is_digit(char c) { return c >= '0' && c <= '9'; }

/* Syntax check of a number token of length n: [+-](nan|inf|infinity) or
 * [+-]digits[.digits][(e|E)[+-]digits], at least one mantissa digit. */
static int number_syntax_ok(const char *s, size_t n)
{
    size_t i = 0;
    if (i < n && (s[i] == '+' || s[i] == '-')) i++;
    if (ieq(s + i, "nan", n - i) || ieq(s + i, "inf", n - i) || ieq(s + i, "infinity", n - i))
        return 1;
    size_t digits = 0;
    while (i < n && is_digit(s[i]))
        i++, digits++;
    if (i < n && s[i] == '.') {
        i++;
        while (i < n && is_digit(s[i]))
            i++, digits++;
    }
    if (digits == 0) return 0;
    if (i < n && (s[i] == 'e' || s[i] == 'E')) {
        i++;
        if (i < n && (s[i] == '+' || s[i] == '-')) i++;
        size_t ed = 0;
        while (i < n && is_digit(s[i]))
            i++, ed++;
        if (ed == 0) return 0;
    }
    return i == n;
}

/* Token of n bytes to float (via double, like Python's float -> float32).
 * Returns 0, -1 malformed, -2 out of float range. */
static int token_to_float(const char *s, size_t n, float *out)
{
    if (n == 0 || n >= NUM_TOKEN_MAX || !number_syntax_ok(s, n)) return -1;
    char tmp[NUM_TOKEN_MAX];
    memcpy(tmp, s, n);
    tmp[n] = '\0';
    double d = strtod(tmp, NULL);
    if (isfinite(d) && fabs(d) > FLT_MAX) return -2;
    *out = (float)d;
    return 0;
}

int qfc_parse_seconds(const char *s, int64_t *t_ns)
{
    if (!s || !t_ns) return -1;
    size_t n = strlen(s);
    if (n == 0 || !number_syntax_ok(s, n)) return -1;
    size_t i = 0;
    int neg = 0;
    if (s[i] == '+' || s[i] == '-') neg = s[i++] == '-';
    if (!is_digit(s[i]) && s[i] != '.') return -1; /* nan / inf */
    /* mantissa digits and the decimal exponent */
    size_t mant_beg = i, n_int = 0;
    while (is_digit(s[i]))
        i++, n_int++;
    size_t frac_beg = i, n_frac = 0;
    if (s[i] == '.') {
        frac_beg = ++i;
        while (is_digit(s[i]))
            i++, n_frac++;
    }
    long e = 0;
    if (s[i] == 'e' || s[i] == 'E') {
        i++;
        int eneg = 0;
        if (s[i] == '+' || s[i] == '-') eneg = s[i++] == '-';
        while (is_digit(s[i])) {
            if (e < 1000000) e = e * 10 + (s[i] - '0');
            i++;
        }
        if (eneg) e = -e;
    }
    /* Horner over the digits whose power of ten (in ns) is >= 0; the first
     * digit below 1 ns decides the rounding. */
    long p = (long)n_int - 1 + e + 9; /* power of the first digit */
    uint64_t acc = 0;
    int round_digit = 0;
    /* the magnitude limit: INT64_MIN is -(INT64_MAX + 1) and fits */
    const uint64_t lim = (uint64_t)INT64_MAX + (neg ? 1u : 0u);
    for (size_t k = 0; k < n_int + n_frac; k++, p--) {
        int d = k < n_int ? s[mant_beg + k] - '0' : s[frac_beg + (k - n_int)] - '0';
        if (p >= 0) {
            if (acc > (lim - (uint64_t)d) / 10) return -2;
            acc = acc * 10 + (uint64_t)d;
        } else {
            if (p == -1) round_digit = d;
            break;
        }
    }
    /* p is now the power of the position after the last digit used */
    for (; p >= 0; p--) {
        if (acc > lim / 10) return -2;
        acc *= 10;
    }
    if (round_digit >= 5) {
        if (acc >= lim) return -2;
        acc++;
    }
    if (!neg)
        *t_ns = (int64_t)acc;
    else /* -acc without a signed overflow at INT64_MIN */
        *t_ns = acc > (uint64_t)INT64_MAX ? INT64_MIN : -(int64_t)acc;
    return 0;
}

/* ---- cursor over one line -------------------------------------------- */

/* Length of the token at s: up to whitespace, NUL or one of `stops`. */
static size_t token_len(const char *s, const char *stops)
{
    size_t n = 0;
    while (s[n] && !is_ws(s[n]) && !strchr(stops, s[n]))
        n++;
    return n;
}

static int read_float(qfc_reader *r, const char **cur, const char *what, float *out)
{
    const char *s = skip_ws(*cur);
    size_t n = token_len(s, "()[],:");
    if (n == 0) {
        if (*s == '\0') return fail(r, r->line, "missing %s", what);
        return fail(r, r->line, "expected %s, found '%c'", what, *s);
    }
    int st = token_to_float(s, n, out);
    if (st == -2) return fail(r, r->line, "%s out of range: '%.*s'", what, (int)n, s);
    if (st != 0) return fail(r, r->line, "malformed %s: '%.*s'", what, n > 40 ? 40 : (int)n, s);
    *cur = s + n;
    return 0;
}

static int expect(qfc_reader *r, const char **cur, const char *lit)
{
    const char *s = skip_ws(*cur);
    size_t n = strlen(lit);
    if (strncmp(s, lit, n) != 0) {
        if (*s == '\0') return fail(r, r->line, "expected '%s', found end of line", lit);
        size_t n_found = token_len(s, "");
        if (n_found == 0) n_found = 1;
        return fail(r, r->line, "expected '%s', found '%.*s'", lit,
                    n_found > 40 ? 40 : (int)n_found, s);
    }
    *cur = s + n;
    return 0;
}

/* ---- PSS -------------------------------------------------------------- */

static int parse_pss(qfc_reader *r, const char *line, qfc_record *rec)
{
    const char *cur = skip_ws(line);
    size_t n = token_len(cur, ":");
    char tbuf[NUM_TOKEN_MAX];
    if (n == 0 || n >= sizeof tbuf) return fail(r, r->line, "malformed time");
    memcpy(tbuf, cur, n);
    tbuf[n] = '\0';
    const int ts = qfc_parse_seconds(tbuf, &rec->t_ns);
    if (ts == -2) return fail(r, r->line, "time out of range: '%.*s'", n > 40 ? 40 : (int)n, cur);
    if (ts != 0) return fail(r, r->line, "malformed time: '%.*s'", n > 40 ? 40 : (int)n, cur);
    cur += n;
    if (expect(r, &cur, ":") != 0) return -1;
    int ndev = 0;
    for (;;) {
        cur = skip_ws(cur);
        if (*cur == '\0') break;
        if (ndev == QFC_MAX_DEVICES)
            return fail(r, r->line, "more than %d devices", QFC_MAX_DEVICES);
        float v[7];
        static const char *const what[7] = {"translation x", "translation y", "translation z",
                                            "quaternion w",  "quaternion x",  "quaternion y",
                                            "quaternion z"};
        for (int k = 0; k < 3; k++)
            if (read_float(r, &cur, what[k], &v[k]) != 0) return -1;
        if (expect(r, &cur, "((") != 0) return -1;
        if (read_float(r, &cur, what[3], &v[3]) != 0) return -1;
        if (expect(r, &cur, "]") != 0) return -1;
        for (int k = 4; k < 7; k++)
            if (read_float(r, &cur, what[k], &v[k]) != 0) return -1;
        if (expect(r, &cur, ")") != 0) return -1;
        rec->dev[ndev].p = (qf_vec3){v[0], v[1], v[2]};
        rec->dev[ndev].q = (qf_quat){v[3], v[4], v[5], v[6]};
        rec->dev[ndev].has_p = 1;
        ndev++;
    }
    if (ndev == 0) return fail(r, r->line, "no device data after the time");
    if (r->ndev == 0)
        r->ndev = ndev;
    else if (ndev != r->ndev)
        return fail(r, r->line, "%d devices, but earlier records have %d", ndev, r->ndev);
    rec->ndev = ndev;
    return 1;
}

/* ---- CSV -------------------------------------------------------------- */

/* Splits line in place at commas, trimming blanks. Returns the field count
 * or -1 (too many). */
static int split_csv(char *line, char **field)
{
    int n = 0;
    char *s = line;
    for (;;) {
        if (n == QFC_MAX_COLUMNS) return -1;
        char *comma = strchr(s, ',');
        if (comma) *comma = '\0';
        char *b = (char *)skip_ws(s);
        char *e = b + strlen(b);
        while (e > b && is_ws(e[-1]))
            *--e = '\0';
        field[n++] = b;
        if (!comma) break;
        s = comma + 1;
    }
    return n;
}

static const char *const csv_names[8] = {"t", "qw", "qx", "qy", "qz", "px", "py", "pz"};

static int parse_csv_header(qfc_reader *r, char *line)
{
    char *field[QFC_MAX_COLUMNS];
    int n = split_csv(line, field);
    if (n < 0) return fail(r, r->line, "more than %d columns", QFC_MAX_COLUMNS);
    for (int k = 0; k < 5; k++) {
        if (k >= n || strcmp(field[k], csv_names[k]) != 0)
            return fail(r, r->line, "CSV header must start with t,qw,qx,qy,qz (column %d is '%s')",
                        k + 1, k < n ? field[k] : "");
        r->csv_col[k] = k;
    }
    int found = 0;
    for (int k = 5; k < 8; k++) {
        for (int c = 5; c < n; c++) {
            if (strcmp(field[c], csv_names[k]) == 0) {
                if (r->csv_col[k] >= 0)
                    return fail(r, r->line, "column %s appears twice", csv_names[k]);
                r->csv_col[k] = c;
            }
        }
        found += r->csv_col[k] >= 0;
    }
    if (found != 0 && found != 3) return fail(r, r->line, "need all of px,py,pz or none of them");
    r->csv_ncol = n;
    r->header_done = 1;
    r->ndev = 1;
    return 0;
}

static int parse_csv_row(qfc_reader *r, char *line, qfc_record *rec)
{
    char *field[QFC_MAX_COLUMNS];
    int n = split_csv(line, field);
    if (n < 0) return fail(r, r->line, "more than %d columns", QFC_MAX_COLUMNS);
    if (n != r->csv_ncol)
        return fail(r, r->line, "expected %d fields as in the header, found %d", r->csv_ncol, n);
    int64_t t_ns;
    const int ts = qfc_parse_seconds(field[0], &t_ns);
    if (ts == -2) return fail(r, r->line, "number out of range in column t: '%.40s'", field[0]);
    if (ts != 0) return fail(r, r->line, "malformed number in column t: '%.40s'", field[0]);
    int has_p = r->csv_col[5] >= 0;
    float v[8] = {0};
    for (int k = 1; k < (has_p ? 8 : 5); k++) {
        const char *f = field[r->csv_col[k]];
        int st = token_to_float(f, strlen(f), &v[k]);
        if (st == -2) return fail(r, r->line, "number out of range in column %s", csv_names[k]);
        if (st != 0)
            return fail(r, r->line, "malformed number in column %s: '%.40s'", csv_names[k], f);
    }
    memset(rec, 0, sizeof *rec);
    rec->t_ns = t_ns;
    rec->ndev = 1;
    rec->dev[0].q = (qf_quat){v[1], v[2], v[3], v[4]};
    rec->dev[0].p = (qf_vec3){v[5], v[6], v[7]};
    rec->dev[0].has_p = has_p;
    return 1;
}

/* ---- candump -L logs ------------------------------------------------------ */

static int hex_value(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    c = (char)lower(c);
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
}

/* "(SEC.USEC) IFACE ID#DATA" or "... ID##FDATA" into *f; 1 a data frame,
 * 0 a frame that is never ours (remote), -1 malformed (error set). */
static int parse_candump_line(qfc_reader *r, const char *s, qf_can_frame *f)
{
    if (*s++ != '(') return fail(r, r->line, "candump: expected '(' and a timestamp");
    const char *close = strchr(s, ')');
    if (!close || close == s) return fail(r, r->line, "candump: bad timestamp");
    for (const char *c = s; c < close; c++)
        if (!is_digit(*c) && *c != '.') return fail(r, r->line, "candump: bad timestamp");
    s = skip_ws(close + 1);
    size_t iface = token_len(s, "");
    if (iface == 0) return fail(r, r->line, "candump: no interface");
    s = skip_ws(s + iface);
    uint32_t id = 0;
    size_t digits = 0;
    for (; hex_value(*s) >= 0; s++, digits++)
        id = id << 4 | (uint32_t)hex_value(*s);
    if ((digits != 3 && digits != 8) || *s != '#')
        return fail(r, r->line, "candump: expected ID#DATA (3 or 8 hex digits)");
    s++;
    memset(f, 0, sizeof *f);
    size_t cap = 8;
    if (*s == '#') { /* CAN FD: a flags nibble, then up to 64 bytes */
        if (hex_value(s[1]) < 0) return fail(r, r->line, "candump: bad FD flags");
        s += 2;
        f->fd = 1;
        cap = 64;
    } else if (*s == 'R' || *s == 'r') {
        return 0; /* a remote frame carries no data */
    }
    size_t n = 0;
    while (*s && !is_ws(*s)) {
        if (*s == '.') {
            s++;
            continue;
        }
        int hi = hex_value(s[0]), lo = hi >= 0 ? hex_value(s[1]) : -1;
        if (lo < 0 || n == cap) return fail(r, r->line, "candump: bad data bytes");
        f->data[n++] = (uint8_t)(hi << 4 | lo);
        s += 2;
    }
    if (*skip_ws(s) != '\0') return fail(r, r->line, "candump: trailing text");
    f->len = (uint8_t)n;
    /* a standard identifier is never qfilter traffic (29-bit ids only) */
    f->id = digits == 8 ? id : 0xFFFFFFFFu;
    return 1;
}

/* The gathered poses as a record: devices 0..ndev-1, missing ones NaN. */
static int emit_candump_record(qfc_reader *r, qfc_record *rec)
{
    r->can_have = 0;
    if (r->ndev == 0) {
        int top = 0;
        for (int d = 0; d < QFC_MAX_DEVICES; d++)
            if (r->can_seen & (1u << d)) top = d;
        r->ndev = top + 1;
        r->can_has_p = r->can_rec.dev[top].has_p;
    }
    if (r->can_seen >> r->ndev)
        return fail(r, r->line, "candump: device id beyond the %d of the first record", r->ndev);
    *rec = r->can_rec;
    rec->ndev = r->ndev;
    for (int d = 0; d < r->ndev; d++) {
        if (r->can_seen & (1u << d)) continue;
        rec->dev[d].q.w = rec->dev[d].q.x = rec->dev[d].q.y = rec->dev[d].q.z = NAN;
        rec->dev[d].p.x = rec->dev[d].p.y = rec->dev[d].p.z = 0.0f;
        rec->dev[d].has_p = r->can_has_p;
    }
    return 1;
}

static void gather_pose(qfc_reader *r, const qf_wire_pose *p)
{
    if (!r->can_have) {
        memset(&r->can_rec, 0, sizeof r->can_rec);
        r->can_have = 1;
        r->can_seen = 0;
        r->can_seq = p->seq;
        r->can_rec.t_ns = p->t_ns;
    }
    r->can_seen |= 1u << p->device;
    r->can_rec.dev[p->device].q = p->q;
    r->can_rec.dev[p->device].p = p->p;
    r->can_rec.dev[p->device].has_p = (p->flags & QF_WIRE_F_POSITION) != 0;
}

/* One candump line: 1 a record is complete in *rec, 0 read on, -1 error. */
static int candump_line(qfc_reader *r, const char *s, qfc_record *rec)
{
    qf_can_frame f;
    int got = parse_candump_line(r, s, &f);
    if (got <= 0) return got;
    qf_wire_pose p;
    if (!qf_can_reasm_push(&r->can, &f, &p)) return 0;
    if (p.device >= QFC_MAX_DEVICES)
        return fail(r, r->line, "candump: device id %u above %d", (unsigned)p.device,
                    QFC_MAX_DEVICES - 1);
    if (r->can_have && p.seq == r->can_seq && (r->can_seen & (1u << p.device)))
        return 0; /* the same pose again (a duplicated FD frame): already held */
    int done = 0;
    if (r->can_have && p.seq != r->can_seq) { /* the next record begins */
        if (emit_candump_record(r, rec) < 0) return -1;
        done = 1;
    }
    gather_pose(r, &p);
    return done;
}

/* ---- records -------------------------------------------------------------- */

static int detect(qfc_reader *r, const char *line)
{
    if (line[0] == '(') {
        r->format = QFC_CANDUMP;
        return 0;
    }
    if (line[0] == 't' && (line[1] == ',' || line[1] == '\0' || is_ws(line[1]))) {
        r->format = QFC_CSV;
        return 0;
    }
    if (strchr(line, ':')) {
        r->format = QFC_PSS;
        return 0;
    }
    return fail(r, r->line,
                "cannot tell the format: expected a CSV header 't,qw,qx,qy,qz,...', PSS "
                "lines 't : x y z ((w] x y z) ...' or candump -L lines '(sec) iface id#data'");
}

int qfc_next(qfc_reader *r, qfc_record *rec)
{
    if (!r || !rec) return -1;
    if (r->failed) return -1;
    for (;;) {
        char *line = r->buf; /* set by next_line when it returns 1 */
        int st = next_line(r, &line);
        if (st == 0 && r->format == QFC_CANDUMP && r->can_have) return emit_candump_record(r, rec);
        if (st <= 0) return st;
        if (r->line == 1 && (unsigned char)line[0] == 0xEF && (unsigned char)line[1] == 0xBB &&
            (unsigned char)line[2] == 0xBF)
            line += 3; /* UTF-8 byte order mark */
        const char *s = skip_ws(line);
        if (*s == '\0' || *s == '#') continue;
        if (r->format == QFC_AUTO && detect(r, s) != 0) return -1;
        if (r->format == QFC_CANDUMP) {
            int got = candump_line(r, s, rec);
            if (got != 0) return got;
            continue;
        }
        if (r->format == QFC_PSS) {
            memset(rec, 0, sizeof *rec);
            return parse_pss(r, s, rec);
        }
        if (!r->header_done) {
            if (parse_csv_header(r, line) != 0) return -1;
            continue;
        }
        return parse_csv_row(r, line, rec);
    }
}

/* ---- writer ----------------------------------------------------------------- */

static int put_num(FILE *f, const char *lead, float v, int decimals)
{
    if (isnan(v)) return fprintf(f, "%snan", lead);
    if (isinf(v)) return fprintf(f, "%s%sinf", lead, v < 0 ? "-" : "");
    return fprintf(f, "%s%.*f", lead, decimals, (double)v);
}

int qfc_write_pss(FILE *f, const qfc_record *rec)
{
    if (!f || !rec || rec->ndev < 1 || rec->ndev > QFC_MAX_DEVICES) return -1;
    /* time in units of 0.1 ms, rounded half away from zero */
    int64_t t = rec->t_ns;
    int neg = t < 0;
    uint64_t mag = neg ? (uint64_t)0 - (uint64_t)t : (uint64_t)t;
    uint64_t ticks = (mag + 50000u) / 100000u;
    int bad = fprintf(f, "%s%" PRIu64 ".%04" PRIu64 " :", neg && ticks ? "-" : "", ticks / 10000u,
                      ticks % 10000u) < 0;
    for (int d = 0; d < rec->ndev; d++) {
        qf_vec3 p = rec->dev[d].p;
        if (!rec->dev[d].has_p) p.x = p.y = p.z = 0.0f;
        qf_quat q = rec->dev[d].q;
        bad |= put_num(f, " ", p.x, 3) < 0;
        bad |= put_num(f, " ", p.y, 3) < 0;
        bad |= put_num(f, " ", p.z, 3) < 0;
        bad |= put_num(f, " ((", q.w, 6) < 0;
        bad |= put_num(f, "] ", q.x, 6) < 0;
        bad |= put_num(f, " ", q.y, 6) < 0;
        bad |= put_num(f, " ", q.z, 6) < 0;
        bad |= fputs(")", f) < 0;
    }
    bad |= fputs("\n", f) < 0;
    return bad ? -1 : 0;
}
