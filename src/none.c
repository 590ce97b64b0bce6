/* SPDX-License-Identifier: MIT */
#include "qfilter/none.h"

#include "family.h"
#include "guard_inline.h"

const qf_none_settings qf_none_defaults = {QF_GUARD_DEFAULTS_INIT};

qf_status qf_none_init(qf_none *f, const qf_none_settings *settings)
{
    const qf_none_settings *s = settings ? settings : &qf_none_defaults;
    const qf_status st =
        QFI_FAMILY_INIT_GUARD(f, s, 1, qf_guard_init); /* only the guard's settings */
    if (st != QF_OK) return st;
    qf_none_reset(f);
    return QF_OK;
}

void qf_none_reset(qf_none *f)
{
    if (f) QFI_FAMILY_RESET(f, qf_guard_reset, QF_QUAT_IDENTITY, qfi_vec3(0.0f, 0.0f, 0.0f));
}

qf_status qf_none_step(qf_none *f, const qf_sample *in, qf_pose *out)
{
    if (!f || !in || !out) return QF_ERR_NULL;
    qf_quat q;
    qf_vec3 p;
    qf_status st = qfi_guard_admit(&f->guard, in, &q, &p);
    if (!QFI_IS_REJECT(st)) {
        f->last.q = q;
        f->last.p = p;
        /* the identity has no history to fill */
        if (st == QF_WARMUP) st = QF_OK;
    }
    *out = f->last;
    return st;
}

qf_status qf_none_set(qf_none_settings *s, const char *key, const char *value)
{
    (void)s;
    (void)key;
    (void)value;
    return QF_ERR_PARAM;
}
