/* SPDX-License-Identifier: MIT */
/* An application of the library built with its own capacities (QF_MAX_TAPS,
 * QF_MAX_TRACE on its command line), run by tests/abi_check.sh against a
 * library built with others. Its objects are malloc'ed at exactly its own
 * sizes, so valgrind sees any write of the library beyond them.
 *   abi_user expect-abi     the calls must return QF_ERR_ABI (mismatch)
 *   abi_user expect-ok      they must work and filter (matching build)
 *   abi_user unchecked      calls the unchecked qf_config_defaults symbol:
 *                           the corruption the check prevents (valgrind
 *                           must report it: the test's negative control) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qfilter/qfilter.h"

int main(int argc, char **argv)
{
    const char *mode = argc > 1 ? argv[1] : "";
    qf_config *c = malloc(sizeof *c);
    qf_chain *ch = malloc(sizeof *ch);
    if (!c || !ch) return 9;
    memset(c, 0, sizeof *c);
    memset(ch, 0, sizeof *ch);
    printf("application: QF_MAX_TAPS %d, sizeof(qf_chain) %zu, sizeof(qf_config) %zu; "
           "library %s: QF_MAX_TAPS %d\n",
           QF_MAX_TAPS, sizeof *ch, sizeof *c, qf_version(), qf_max_taps());
    int rc = 0;
    if (strcmp(mode, "unchecked") == 0) {
        (qf_config_defaults)(c, QF_FILTER_SPFIR); /* no check: writes the library's size */
    } else if (strcmp(mode, "expect-abi") == 0) {
        const qf_status a = qf_abi_check();
        const qf_status d = qf_config_defaults(c, QF_FILTER_SPFIR);
        const qf_status p = qf_config_parse(c, "spfir predict=2", NULL);
        const qf_status i = qf_chain_init(ch, c);
        const qf_sample s = {1000, {1.0f, 0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}, 0};
        qf_pose out;
        const qf_status st = qf_chain_step(ch, &s, &out);
        printf("qf_abi_check %s, qf_config_defaults %s, qf_config_parse %s, qf_chain_init %s, "
               "qf_chain_step %s\n",
               qf_status_str(a), qf_status_str(d), qf_status_str(p), qf_status_str(i),
               qf_status_str(st));
        rc = a == QF_ERR_ABI && d == QF_ERR_ABI && p == QF_ERR_ABI && i == QF_ERR_ABI &&
                     st == QF_ERR_PARAM
                 ? 0
                 : 1;
    } else if (strcmp(mode, "expect-ok") == 0) {
        qf_status st = qf_config_parse(c, "spfir predict=2", NULL);
        if (st == QF_OK) st = qf_chain_init(ch, c);
        float q = 0.0f;
        for (int k = 0; k < 100 && !qf_status_is_error(st); k++) {
            const float a = 0.01f * (float)k;
            const qf_sample s = {
                1000 + 8333333LL * k, {cosf(a), sinf(a), 0.0f, 0.0f}, {0, 0, 0}, 0};
            qf_pose out;
            st = qf_chain_step(ch, &s, &out);
            q = out.q.w;
        }
        printf("matching build: last status %s, w %.6f\n", qf_status_str(st), (double)q);
        rc = st == QF_OK && q > 0.0f && q < 1.0f ? 0 : 1;
    } else {
        rc = 2;
    }
    free(ch);
    free(c);
    return rc;
}
