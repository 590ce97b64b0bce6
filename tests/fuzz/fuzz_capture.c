/* SPDX-License-Identifier: MIT */
/*
 * libFuzzer target for the capture reader (make fuzz-capture). Every input
 * is read in each format; the reader must return records with a valid
 * device count and end with 0 or -1 (with a "NAME:LINE: ..." message),
 * never crash, overflow or hit undefined behaviour. Records are written back
 * as PSS and re-read: the writer's output must parse.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture.h"

static qfc_reader reader, reread;

static void check_roundtrip(const qfc_record *rec)
{
    char line[QFC_LINE_MAX];
    FILE *f = tmpfile();
    if (!f) return;
    if (qfc_write_pss(f, rec) != 0) abort();
    long n = ftell(f);
    rewind(f);
    size_t got = fread(line, 1, sizeof line, f);
    fclose(f);
    if (n <= 0 || got != (size_t)n) abort();
    qfc_record back;
    if (qfc_open_mem(&reread, line, got, QFC_PSS, "roundtrip") != 0) abort();
    if (qfc_next(&reread, &back) != 1 || back.ndev != rec->ndev) abort();
    if (qfc_next(&reread, &back) != 0) abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const qfc_format formats[3] = {QFC_AUTO, QFC_PSS, QFC_CSV};
    for (int k = 0; k < 3; k++) {
        if (qfc_open_mem(&reader, data, size, formats[k], "fuzz") != 0) abort();
        qfc_record rec;
        int st, n = 0;
        while ((st = qfc_next(&reader, &rec)) == 1) {
            if (rec.ndev < 1 || rec.ndev > QFC_MAX_DEVICES) abort();
            if (k == 0 && n++ < 4) check_roundtrip(&rec);
        }
        if (st != 0 && st != -1) abort();
        if (st == -1 && strncmp(qfc_error(&reader), "fuzz:", 5) != 0) abort();
        if (qfc_next(&reader, &rec) != st) abort(); /* end and errors are sticky */
        qfc_close(&reader);
    }
    return 0;
}
