/* SPDX-License-Identifier: MIT */
/* CSV rows of filter outputs (pose_csv.h). */
#include "pose_csv.h"

#include <inttypes.h>

void qfo_csv_header(FILE *f, int has_p)
{
    fputs(has_p ? "t,qw,qx,qy,qz,status,px,py,pz\n" : "t,qw,qx,qy,qz,status\n", f);
}

void qfo_csv_row(FILE *f, int64_t t_ns, const qf_pose *out, qf_status status, int has_p)
{
    /* the magnitude through uint64 so INT64_MIN prints too */
    uint64_t mag = t_ns < 0 ? (uint64_t)0 - (uint64_t)t_ns : (uint64_t)t_ns;
    fprintf(f, "%s%" PRIu64 ".%09" PRIu64 ",%.9g,%.9g,%.9g,%.9g,%s", t_ns < 0 ? "-" : "",
            mag / 1000000000u, mag % 1000000000u, (double)out->q.w, (double)out->q.x,
            (double)out->q.y, (double)out->q.z, qf_status_str(status));
    if (has_p) fprintf(f, ",%.9g,%.9g,%.9g", (double)out->p.x, (double)out->p.y, (double)out->p.z);
    fputc('\n', f);
}
