/* SPDX-License-Identifier: MIT */
#include "qfilter/fx_none.h"

#include "family.h"
#include "fx_inline.h"

const qf_fx_none_settings qf_fx_none_defaults = {QF_GUARD_DEFAULTS_INIT};

qf_status qf_fx_none_init(qf_fx_none *f, const qf_fx_none_settings *settings)
{
    const qf_fx_none_settings *s = settings ? settings : &qf_fx_none_defaults;
    const qf_status st = QFI_FAMILY_INIT_GUARD(f, s, 1, qf_fx_guard_init);
    if (st != QF_OK) return st;
    qf_fx_none_reset(f);
    return QF_OK;
}

void qf_fx_none_reset(qf_fx_none *f)
{
    if (f) QFI_FAMILY_RESET(f, qf_fx_guard_reset, QF_FX_QUAT_IDENTITY, qfi_fx_pos(0, 0, 0));
}

qf_status qf_fx_none_step(qf_fx_none *f, const qf_fx_sample *in, qf_fx_pose *out)
{
    if (!f || !in || !out) return QF_ERR_NULL;
    qf_fx_quat q;
    qf_fx_pos p;
    qf_status st = qf_fx_guard_admit(&f->guard, in, &q, &p);
    if (st <= QF_RESET_GAP) {
        f->last.q = q;
        f->last.p = p;
        if (st == QF_WARMUP) st = QF_OK; /* warm-up length 1 */
    }
    *out = f->last;
    return st;
}

qf_status qf_fx_none_set(qf_fx_none_settings *s, const char *key, const char *value)
{
    return qf_none_set(s, key, value);
}
