/* SPDX-License-Identifier: MIT */
/* make sizes: bytes of each instance type. The families come from
 * qfilter/families.def, so a newly registered family shows up here. */
#include <stdio.h>

#include "qfilter/qfilter.h"

int main(void)
{
    printf("%-24s %8s\n", "instance", "bytes");
    printf("%-24s %8zu\n", "qf_chain", sizeof(qf_chain));
    printf("%-24s %8zu\n", "qf_config", sizeof(qf_config));
#define QF_FAMILY(name, NAME) printf("%-24s %8zu\n", "qf_" #name, sizeof(qf_##name));
#include "qfilter/families.def"
#undef QF_FAMILY
    printf("%-24s %8zu\n", "qf_predict", sizeof(qf_predict));
    printf("%-24s %8zu\n", "qf_guard", sizeof(qf_guard));
    printf("%-24s %8zu\n", "qf_sample", sizeof(qf_sample));
    printf("%-24s %8zu\n", "qf_pose", sizeof(qf_pose));
    return 0;
}
