/* SPDX-License-Identifier: MIT */
/*
 * Capture files: a streaming reader (bounded memory, no malloc) and a PSS
 * writer, shared by qf-replay, the tests and the fuzzer. Host tool code
 * (uses stdio); not part of the library.
 *
 * Formats (docs/captures.md has the full description):
 *
 *   QFC_PSS  space-separated text of the Personal Space Station (thesis
 *            table 4.2), one record per line:
 *                t : x y z ((w] x y z) x y z ((w] x y z) ...
 *            t in seconds, then per device a translation in metres and an
 *            orientation quaternion, scalar first, written "((w] x y z)".
 *            1..QFC_MAX_DEVICES devices; the count is fixed by the first
 *            record. Every device has a position (has_p = 1).
 *
 *   QFC_CSV  one header row whose first columns are t,qw,qx,qy,qz;
 *            px,py,pz (all three, anywhere in the header) give a position;
 *            other columns are ignored. t in seconds. One device.
 *
 *   Both: numbers are decimal ([+-]digits[.digits][e[+-]digits]) or
 *   nan/inf (any case, signed). A dropout is written as nan: the record is
 *   still returned (its quaternion is NaN; the library guard rejects it).
 *   Times are converted to int64 nanoseconds exactly from the decimal text
 *   (digits below 1 ns are rounded half away from zero), never through a
 *   float. Blank lines and lines starting with '#' are skipped. A trailing
 *   '\r' (CRLF files) is ignored. A line longer than QFC_LINE_MAX - 1 bytes
 *   is an error.
 *
 *   QFC_CANDUMP  a can-utils `candump -L` log of qfilter CAN traffic
 *            (docs/wire-format.md, "CAN"; identifier base QF_CAN_DEFAULT_BASE):
 *                (SEC.USEC) IFACE ID#DATA        classic frame
 *                (SEC.USEC) IFACE ID##FDATA      CAN FD frame (F: flags nibble)
 *            ID is hex, 3 digits standard or 8 extended; DATA hex byte pairs
 *            ('.' separators allowed); ID#R... remote frames and error
 *            frames are read and ignored, as is foreign traffic. Frames are
 *            reassembled with qf_can_reasm (port/wire/can.h) exactly as the
 *            bridge does; the poses of one sequence number make a record
 *            (device d of the pose frame is device d of the record, t is the
 *            pose's own timestamp, not candump's). The device count is fixed
 *            by the first record (its highest device id + 1, at most
 *            QFC_MAX_DEVICES); a device whose pose is missing from a later
 *            record (a lost fragment) is a dropout there: NaN quaternion.
 *
 *   QFC_AUTO picks CSV if the first line starts with "t,", candump if it
 *   starts with '(' and PSS if it contains ':'.
 *
 * Errors are sticky: after qfc_next() returns -1, qfc_error() says
 * "FILE:LINE: message" and every later call returns -1.
 */
#ifndef QFILTER_CAPTURE_H
#define QFILTER_CAPTURE_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "can.h"
#include "qfilter/types.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { QFC_AUTO, QFC_PSS, QFC_CSV, QFC_CANDUMP } qfc_format;

#define QFC_MAX_DEVICES 8
#define QFC_LINE_MAX    4096  /* longest accepted line, newline included */
#define QFC_BUF_SIZE    16384 /* read buffer; > QFC_LINE_MAX */
#define QFC_MAX_COLUMNS 64    /* CSV columns (header fields) */

typedef struct {
    int64_t t_ns; /* sample time, ns (from seconds in the file) */
    int ndev;     /* devices in this record, 1..QFC_MAX_DEVICES */
    struct {
        qf_quat q; /* as in the file: not normalised, sign as recorded, NaN for dropouts */
        qf_vec3 p; /* metres, valid when has_p */
        int has_p; /* the format carries a position for this device */
    } dev[QFC_MAX_DEVICES];
} qfc_record;

typedef struct qfc_reader {
    qfc_format format; /* resolved (never QFC_AUTO after the first record) */
    FILE *file;        /* NULL for memory input */
    int close_file;    /* 1 if qfc_close must fclose it */
    const unsigned char *mem;
    size_t mem_len, mem_pos;
    char buf[QFC_BUF_SIZE];
    size_t beg, end; /* unread bytes buf[beg..end) */
    int eof;         /* the source has no more bytes */
    long line;       /* number of the line last read (1-based) */
    int failed;      /* sticky error */
    int header_done; /* CSV: header parsed */
    int ndev;        /* devices per record (0 until the first record) */
    int csv_ncol;    /* CSV: fields per row */
    int csv_col[8];  /* CSV: column of t,qw,qx,qy,qz,px,py,pz (-1: absent) */
    char name[256];
    char err[672]; /* name + line + message */
    /* candump: the reassembler, and the record being gathered */
    qf_can_reasm can;
    qfc_record can_rec;
    int can_have;      /* can_rec holds at least one pose */
    uint32_t can_seq;  /* their sequence number */
    unsigned can_seen; /* bit d: device d's pose is in can_rec */
    int can_has_p;     /* the first record's poses carry positions */
} qfc_reader;

/* Open a file ("-" reads stdin). Returns 0, or -1 with qfc_error() set. */
int qfc_open(qfc_reader *r, const char *path, qfc_format fmt);
/* Read from a memory buffer (not copied; must outlive the reader). `name`
 * is used in error messages (NULL: "<memory>"). */
int qfc_open_mem(qfc_reader *r, const void *data, size_t len, qfc_format fmt, const char *name);
/* Next record: 1 a record, 0 end of input, -1 error. */
int qfc_next(qfc_reader *r, qfc_record *rec);
/* "FILE:LINE: message" of the last error ("" if none). */
const char *qfc_error(const qfc_reader *r);
void qfc_close(qfc_reader *r);

/* Write one record as a PSS line (thesis table 4.2 precision: t 0.1 ms,
 * positions 1 mm, quaternion components 1e-6; NaN as "nan"). Returns 0,
 * or -1 on a write error or a bad record. */
int qfc_write_pss(FILE *f, const qfc_record *rec);

/* Parse decimal seconds (whole string) into nanoseconds exactly as
 * described above. Returns 0; -1 for malformed text; -2 for a well-formed
 * number whose nanoseconds do not fit int64 (INT64_MIN..INT64_MAX, both
 * included). *t_ns is written only on 0. */
int qfc_parse_seconds(const char *s, int64_t *t_ns);

#ifdef __cplusplus
}
#endif
#endif
