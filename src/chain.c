/* SPDX-License-Identifier: MIT */
#include "qfilter/chain.h"

#include <string.h>

#include "parse.h"

/* Adapters from the registry's untyped calls to each family's typed API. */
#define QF_FAMILY(name, NAME)                                                                      \
    static qf_status name##_init_(void *f, const void *s)                                          \
    {                                                                                              \
        return qf_##name##_init((qf_##name *)f, (const qf_##name##_settings *)s);                  \
    }                                                                                              \
    static void name##_reset_(void *f) { qf_##name##_reset((qf_##name *)f); }                      \
    static qf_status name##_step_(void *f, const qf_sample *in, qf_pose *out)                      \
    {                                                                                              \
        return qf_##name##_step((qf_##name *)f, in, out);                                          \
    }                                                                                              \
    static qf_status name##_set_(void *s, const char *k, const char *v)                            \
    {                                                                                              \
        return qf_##name##_set((qf_##name##_settings *)s, k, v);                                   \
    }
#include "qfilter/families.def"
#undef QF_FAMILY

typedef struct family_ops {
    const char *name;
    const void *defaults;
    size_t settings_size;
    size_t guard_offset;
    qf_status (*init)(void *f, const void *s);
    void (*reset)(void *f);
    qf_status (*step)(void *f, const qf_sample *in, qf_pose *out);
    qf_status (*set)(void *s, const char *k, const char *v);
} family_ops;

static const family_ops families[QF_FILTER_COUNT] = {
#define QF_FAMILY(name, NAME)                                                                      \
    {#name,                                                                                        \
     &qf_##name##_defaults,                                                                        \
     sizeof(qf_##name##_settings),                                                                 \
     offsetof(qf_##name##_settings, guard),                                                        \
     name##_init_,                                                                                 \
     name##_reset_,                                                                                \
     name##_step_,                                                                                 \
     name##_set_},
#include "qfilter/families.def"
#undef QF_FAMILY
};

const char *qf_family_name(qf_family family)
{
    return (unsigned)family < QF_FILTER_COUNT ? families[family].name : NULL;
}

qf_status qf_family_from_name(const char *name, qf_family *family)
{
    if (!name || !family) return QF_ERR_NULL;
    for (int i = 0; i < QF_FILTER_COUNT; i++) {
        if (qfp_eq(name, families[i].name)) {
            *family = (qf_family)i;
            return QF_OK;
        }
    }
    return QF_ERR_PARAM;
}

qf_status(qf_config_defaults)(qf_config *c, qf_family family)
{
    if (!c) return QF_ERR_NULL;
    if ((unsigned)family >= QF_FILTER_COUNT) return QF_ERR_PARAM;
    memset(c, 0, sizeof *c);
    c->family = family;
    memcpy(&c->s, families[family].defaults, families[family].settings_size);
    c->guard = qf_guard_defaults;
    c->predict = 0;
    c->predictor = qf_predict_defaults;
    return QF_OK;
}

static qf_status set_trace_weights(qf_config *c, const char *v)
{
    if (qfp_eq(v, "binomial"))
        c->predictor.weights = QF_TRACE_BINOMIAL;
    else if (qfp_eq(v, "uniform"))
        c->predictor.weights = QF_TRACE_UNIFORM;
    else
        return QF_ERR_PARAM;
    return QF_OK;
}

qf_status(qf_config_set)(qf_config *c, const char *key, const char *value)
{
    if (!c || !key || !value) return QF_ERR_NULL;
    if ((unsigned)c->family >= QF_FILTER_COUNT) return QF_ERR_PARAM;
    float f;
    if (qfp_eq(key, "predict")) {
        if (qfp_float(value, &f) != QF_OK) return QF_ERR_PARAM;
        c->predict = 1;
        c->predictor.tau = f;
        return QF_OK;
    }
    if (qfp_eq(key, "trace")) return qfp_int(value, &c->predictor.trace);
    if (qfp_eq(key, "trace_weights")) return set_trace_weights(c, value);
    if (qfp_eq(key, "unit_tolerance")) return qfp_float(value, &c->guard.unit_tolerance);
    if (qfp_eq(key, "max_jump")) return qfp_float(value, &c->guard.max_jump_rad);
    if (qfp_eq(key, "max_gap_ms")) {
        /* |f| <= 9e9 ms: f * 1e6 fits int64 (no float-to-integer overflow) */
        if (qfp_float(value, &f) != QF_OK || !(f >= -9.0e9f && f <= 9.0e9f)) return QF_ERR_PARAM;
        c->guard.max_gap_ns = (int64_t)((double)f * 1e6);
        return QF_OK;
    }
    return families[c->family].set(&c->s, key, value);
}

static int is_space(char ch) { return ch == ' ' || ch == '\t' || ch == '\n' || ch == '\r'; }

qf_status(qf_config_parse)(qf_config *c, const char *text, size_t *err_pos)
{
    if (!c || !text) return QF_ERR_NULL;
    qf_config work = *c;
    char tok[512];
    size_t i = 0;
    int first = 1;
    while (text[i]) {
        if (is_space(text[i])) {
            i++;
            continue;
        }
        if (text[i] == '#') { /* comment to end of line */
            while (text[i] && text[i] != '\n')
                i++;
            continue;
        }
        size_t start = i, n = 0;
        while (text[i] && !is_space(text[i])) {
            if (n + 1 >= sizeof tok) {
                if (err_pos) *err_pos = start;
                return QF_ERR_PARAM;
            }
            tok[n++] = text[i++];
        }
        tok[n] = '\0';
        char *eq = strchr(tok, '=');
        qf_status st;
        if (!eq) {
            qf_family fam;
            st = first ? qf_family_from_name(tok, &fam) : QF_ERR_PARAM;
            if (st == QF_OK) st = (qf_config_defaults)(&work, fam);
        } else {
            *eq = '\0';
            st = (qf_config_set)(&work, tok, eq + 1);
        }
        if (st != QF_OK) {
            if (err_pos) *err_pos = start;
            return st;
        }
        first = 0;
    }
    *c = work;
    return QF_OK;
}

qf_status(qf_chain_init)(qf_chain *ch, const qf_config *c)
{
    if (!ch || !c) return QF_ERR_NULL;
    if ((unsigned)c->family >= QF_FILTER_COUNT) return QF_ERR_PARAM;
    const family_ops *ops = &families[c->family];
    qf_config cfg = *c;
    memcpy((char *)&cfg.s + ops->guard_offset, &cfg.guard, sizeof cfg.guard);
    qf_status st = ops->init(&ch->f, &cfg.s);
    if (st != QF_OK) return st;
    if (cfg.predict) {
        st = qf_predict_init(&ch->predictor, &cfg.predictor);
        if (st != QF_OK) return st;
    }
    ch->config = cfg;
    return QF_OK;
}

/* The ABI-checked forms (chain.h): the caller's build values against ours. */
static int abi_matches(int abi_version, int max_taps, int max_trace, size_t config_size)
{
    return qf_abi_check_(abi_version, max_taps, max_trace) == QF_OK &&
           config_size == sizeof(qf_config);
}

qf_status qf_config_defaults_abi(qf_config *c, qf_family family, int abi_version, int max_taps,
                                 int max_trace, size_t config_size)
{
    if (!abi_matches(abi_version, max_taps, max_trace, config_size)) return QF_ERR_ABI;
    return (qf_config_defaults)(c, family);
}

qf_status qf_config_set_abi(qf_config *c, const char *key, const char *value, int abi_version,
                            int max_taps, int max_trace, size_t config_size)
{
    if (!abi_matches(abi_version, max_taps, max_trace, config_size)) return QF_ERR_ABI;
    return (qf_config_set)(c, key, value);
}

qf_status qf_config_parse_abi(qf_config *c, const char *text, size_t *err_pos, int abi_version,
                              int max_taps, int max_trace, size_t config_size)
{
    if (!abi_matches(abi_version, max_taps, max_trace, config_size)) {
        if (err_pos) *err_pos = 0;
        return QF_ERR_ABI;
    }
    return (qf_config_parse)(c, text, err_pos);
}

qf_status qf_chain_init_abi(qf_chain *ch, const qf_config *c, int abi_version, int max_taps,
                            int max_trace, size_t chain_size, size_t config_size)
{
    if (!ch || !c) return QF_ERR_NULL;
    if (!abi_matches(abi_version, max_taps, max_trace, config_size) ||
        chain_size != sizeof(qf_chain)) {
        /* config.family is the first member of every build's qf_chain: an
         * out-of-range family makes step and reset refuse the chain */
        ch->config.family = QF_FILTER_COUNT;
        return QF_ERR_ABI;
    }
    return (qf_chain_init)(ch, c);
}

void qf_chain_reset(qf_chain *ch)
{
    if (!ch || (unsigned)ch->config.family >= QF_FILTER_COUNT) return;
    families[ch->config.family].reset(&ch->f);
    if (ch->config.predict) qf_predict_reset(&ch->predictor);
}

qf_status qf_chain_step(qf_chain *ch, const qf_sample *in, qf_pose *out)
{
    if (!ch || !in || !out) return QF_ERR_NULL;
    if ((unsigned)ch->config.family >= QF_FILTER_COUNT) return QF_ERR_PARAM;
    /* the smoother writes straight into *out, and the predictor reads it
     * there and overwrites it (qf_predict_step allows in == out): no pose
     * copies between the stages */
    qf_status st = families[ch->config.family].step(&ch->f, in, out);
    if (!ch->config.predict || st == QF_ERR_NULL || st == QF_ERR_PARAM) return st;
    return qf_predict_step(&ch->predictor, st, out, out);
}

qf_status qf_chain_peek(const qf_chain *ch, float tau, qf_pose *out)
{
    if (!ch || !out) return QF_ERR_NULL;
    if ((unsigned)ch->config.family >= QF_FILTER_COUNT) return QF_ERR_PARAM;
    if (ch->config.predict) return qf_predict_peek(&ch->predictor, tau, out);
    return QF_ERR_PARAM;
}

size_t qf_chain_sizeof(void) { return sizeof(qf_chain); }
size_t qf_config_sizeof(void) { return sizeof(qf_config); }
