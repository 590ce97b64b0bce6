/* SPDX-License-Identifier: MIT */
/*
 * qfc-dump: print what the C capture reader reads, for tests and format
 * conversion.
 *
 *     qfc-dump [--format auto|pss|csv|candump] [--pss] CAPTURE   (CAPTURE "-" = stdin)
 *
 * Default output: CSV t_ns,dev,qw,qx,qy,qz,has_p,px,py,pz, one row per
 * device per record, values %.9g (the float32 values exactly). --pss writes
 * the records as PSS lines (qfc_write_pss) instead.
 * Exit status: 0 done, 1 bad input, 2 bad usage.
 */
#include <inttypes.h>
#include <stdio.h>
#include <string.h>

#include "capture.h"

int main(int argc, char **argv)
{
    qfc_format format = QFC_AUTO;
    int pss = 0;
    const char *path = NULL;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--pss") == 0) {
            pss = 1;
        } else if (strcmp(argv[i], "--format") == 0 && i + 1 < argc) {
            const char *v = argv[++i];
            if (strcmp(v, "auto") == 0)
                format = QFC_AUTO;
            else if (strcmp(v, "pss") == 0)
                format = QFC_PSS;
            else if (strcmp(v, "csv") == 0)
                format = QFC_CSV;
            else if (strcmp(v, "candump") == 0)
                format = QFC_CANDUMP;
            else {
                fprintf(stderr, "qfc-dump: bad --format '%s'\n", v);
                return 2;
            }
        } else if (!path && (argv[i][0] != '-' || strcmp(argv[i], "-") == 0)) {
            path = argv[i];
        } else {
            fprintf(stderr, "usage: qfc-dump [--format auto|pss|csv|candump] [--pss] CAPTURE\n");
            return 2;
        }
    }
    if (!path) {
        fprintf(stderr, "usage: qfc-dump [--format auto|pss|csv|candump] [--pss] CAPTURE\n");
        return 2;
    }
    static qfc_reader r;
    if (qfc_open(&r, path, format) != 0) {
        fprintf(stderr, "qfc-dump: %s\n", qfc_error(&r));
        return 1;
    }
    if (!pss) puts("t_ns,dev,qw,qx,qy,qz,has_p,px,py,pz");
    qfc_record rec;
    int st;
    while ((st = qfc_next(&r, &rec)) > 0) {
        if (pss) {
            if (qfc_write_pss(stdout, &rec) != 0) {
                fprintf(stderr, "qfc-dump: write error\n");
                return 1;
            }
            continue;
        }
        for (int d = 0; d < rec.ndev; d++)
            printf("%" PRId64 ",%d,%.9g,%.9g,%.9g,%.9g,%d,%.9g,%.9g,%.9g\n", rec.t_ns, d,
                   (double)rec.dev[d].q.w, (double)rec.dev[d].q.x, (double)rec.dev[d].q.y,
                   (double)rec.dev[d].q.z, rec.dev[d].has_p, (double)rec.dev[d].p.x,
                   (double)rec.dev[d].p.y, (double)rec.dev[d].p.z);
    }
    qfc_close(&r);
    if (st < 0) {
        fprintf(stderr, "qfc-dump: %s\n", qfc_error(&r));
        return 1;
    }
    return fflush(stdout) == 0 ? 0 : 1;
}
