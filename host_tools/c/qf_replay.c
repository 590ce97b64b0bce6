/* SPDX-License-Identifier: MIT */
/*
 * qf-replay: run a capture through a filter chain and print the outputs.
 *
 *     qf-replay [options] CAPTURE        (CAPTURE "-" reads stdin)
 *
 * Output (stdout): CSV with the header t,qw,qx,qy,qz,status, followed by
 * px,py,pz when the capture carries positions; one row per input sample,
 * rejected ones included (they repeat the held output, status reject_*).
 * t is the input's time in seconds with exactly 9 decimals (the int64 ns
 * printed exactly); quaternion and position components are printed with
 * %.9g (float32 round-trips); status is qf_status_str().
 *
 * The tool holds no filter logic: every setting is one key=value of the
 * chain's settings text (include/qfilter/chain.h), applied with
 * qf_config_set() after the --config file, in command-line order, and the
 * filter is built with qf_chain_init(). Options follow the syntax of every
 * tool (tool_common.h): "--name VALUE", "--name=VALUE" and "name=VALUE" are
 * the same, '-' and '_' in a name too, and any name that is not one of the
 * tool's own options is a chain key ("--predict 2" = "predict=2"). Memory use
 * is constant (one record at a time, after the first QFT_MOVE_WINDOW that the
 * default device rule looks at), so captures of any length stream through.
 *
 * Exit status: 0 done, 1 bad input (capture or settings), 2 bad usage.
 */
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture.h"
#include "pose_csv.h"
#include "qfilter/fx_chain.h"
#include "qfilter/qfilter.h"
#include "tool_common.h"

#define CONFIG_MAX 65536 /* bytes of a --config file */

static void usage(FILE *f)
{
    fputs("usage: qf-replay [options] [KEY=VALUE ...] CAPTURE   (CAPTURE '-' = stdin)\n"
          "Replays a capture (PSS text, CSV t,qw,qx,qy,qz[,px,py,pz] or a candump -L log\n"
          "of qfilter CAN frames) through a filter\n"
          "chain; prints CSV t,qw,qx,qy,qz,status[,px,py,pz], one row per input sample.\n"
          "Every option is also written NAME=VALUE or --NAME=VALUE; '-' and '_' in a\n"
          "name are the same (--trace-weights uniform = trace_weights=uniform).\n"
          "  --format auto|pss|csv|candump  capture format (default auto)\n"
          "  --device N|auto          device of a multi-device capture (default auto: the\n"
          "                           first device that moves more than 5 deg within the\n"
          "                           first 512 records, else 0)\n"
          "  --filter NAME            filter family (see --list-filters; default none)\n"
          "  --config FILE            settings text (qf_config_parse), applied first\n"
          "  --fixed                  the fixed-point build (qf_fx_chain; float samples in\n"
          "                           and out, qf_fx_chain_step_float)\n"
          "  --set KEY=VALUE          any chain key (e.g. max_gap_ms=100)\n"
          "  --KEY VALUE, KEY=VALUE   any settings key (--list-keys, docs/filters.md), e.g.\n"
          "  --kernel a,b,c           kernel=        --future R         future=\n"
          "  --predict TAU            predict=       --trace N          trace=\n"
          "  --trace-weights binomial|uniform        trace_weights=\n"
          "  --alpha A                alpha=         --tau T            tau=\n"
          "  --interp slerp|lerp      interp=\n"
          "  --model cv|ca            model=         --process Q        process=\n"
          "  --measure R              measure=\n"
          "  --min-cutoff HZ          min_cutoff=    --beta B           beta=\n"
          "  --d-cutoff HZ            d_cutoff=      --max-gap-ms MS    max_gap_ms=\n"
          "  --unit-tolerance X, --max-jump RAD, --binomial N, --asymmetric K,\n"
          "  --beta-position S, --knots/--weights0..3/--slow/--fast/... (adaptive)\n"
          "  --list-filters           print the registered families and exit\n"
          "  --list-keys              print each family's keys and exit\n"
          "  --version                print the version and exit\n"
          "  --help                   this text\n"
          "Options after --config override it. Exit: 0 ok, 1 bad input, 2 bad usage.\n",
          f);
}

/* Prints "qf-replay: MESSAGE" as one line on stderr; returns code. */
static int die(int code, const char *fmt, ...)
{
    fputs("qf-replay: ", stderr);
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    return code;
}

/* Reads a --config file into buf (NUL-terminated). 0, or -1 with a message. */
static int read_config(const char *path, char *buf, size_t cap, char *msg, size_t msg_cap)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(msg, msg_cap, "%s: cannot open", path);
        return -1;
    }
    size_t n = fread(buf, 1, cap - 1, f);
    int too_big = n == cap - 1 && fgetc(f) != EOF;
    int err = ferror(f);
    fclose(f);
    if (err || too_big) {
        snprintf(msg, msg_cap, "%s: %s", path, err ? "read error" : "larger than 64 KiB");
        return -1;
    }
    buf[n] = '\0';
    if (strlen(buf) != n) {
        snprintf(msg, msg_cap, "%s: NUL byte in settings", path);
        return -1;
    }
    return 0;
}

/* The settings requested on the command line, applied in order. */
typedef struct {
    const char *option; /* as typed, for messages */
    char kv[512];       /* key=value */
} setting;

int main(int argc, char **argv)
{
    static char config_text[CONFIG_MAX];
    static setting settings[256];
    static char out_buf[1 << 16];
    int n_settings = 0;
    const char *capture = NULL, *config_path = NULL, *filter_name = NULL;
    qfc_format format = QFC_AUTO;
    long device = -1; /* auto */
    int fixed = 0;    /* --fixed: qf_fx_chain */

    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i];
        if (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0) {
            usage(stdout);
            return 0;
        }
        if (strcmp(arg, "--version") == 0) {
            puts("qf-replay (qfilter) " QFT_VERSION);
            return 0;
        }
        if (strcmp(arg, "--fixed") == 0) {
            fixed = 1;
            continue;
        }
        if (strcmp(arg, "--list-filters") == 0) {
            for (int f = 0; f < QF_FILTER_COUNT; f++)
                puts(qf_family_name((qf_family)f));
            return 0;
        }
        if (strcmp(arg, "--list-keys") == 0) {
            printf("chain: %s\n", QFT_CHAIN_KEYS);
            for (int f = 0; f < QF_FILTER_COUNT; f++) {
                const char *keys = qft_family_keys(qf_family_name((qf_family)f));
                printf("%s: %s\n", qf_family_name((qf_family)f), keys ? keys : "?");
            }
            return 0;
        }
        /* --opt VALUE, --opt=VALUE or opt=VALUE */
        char name[64];
        const char *value;
        size_t word = qft_setting_word(arg);
        const int dashed = arg[0] == '-' && arg[1] == '-' && arg[2] != '\0';
        if (!dashed && !word) {
            if (arg[0] == '-' && strcmp(arg, "-") != 0)
                return die(2, "unknown option '%s' (see --help)", arg);
            if (capture) return die(2, "more than one capture given ('%s')", arg);
            capture = arg;
            continue;
        }
        const char *body = dashed ? arg + 2 : arg;
        const char *eq = strchr(body, '=');
        if (eq) {
            if (qft_canon(body, (size_t)(eq - body), name, sizeof name) != 0)
                return die(2, "unknown option '%s'", arg);
            value = eq + 1;
        } else {
            if (qft_canon(body, strlen(body), name, sizeof name) != 0)
                return die(2, "unknown option '%s'", arg);
            if (i + 1 >= argc) return die(2, "option %s needs a value", arg);
            value = argv[++i];
        }
        if (strcmp(name, "format") == 0) {
            if (strcmp(value, "auto") == 0)
                format = QFC_AUTO;
            else if (strcmp(value, "pss") == 0)
                format = QFC_PSS;
            else if (strcmp(value, "csv") == 0)
                format = QFC_CSV;
            else if (strcmp(value, "candump") == 0)
                format = QFC_CANDUMP;
            else
                return die(2, "--format must be auto, pss, csv or candump, not '%s'", value);
        } else if (strcmp(name, "device") == 0) {
            char *end;
            device = strtol(value, &end, 10);
            if (strcmp(value, "auto") == 0)
                device = -1;
            else if (*value == '\0' || *end != '\0' || device < 0 || device >= QFC_MAX_DEVICES)
                return die(2, "--device must be an integer 0..7 or auto, not '%s'", value);
        } else if (strcmp(name, "filter") == 0) {
            filter_name = value;
        } else if (strcmp(name, "config") == 0) {
            config_path = value;
        } else {
            const int generic = strcmp(name, "set") == 0;
            int known = generic;
            for (int f = 0; f < QF_FILTER_COUNT && !known; f++)
                known = qft_is_key(qf_family_name((qf_family)f), name);
            if (!known)
                return die(2,
                           "unknown option '%s' (see --help): not an option of qf-replay nor a "
                           "settings key; chain keys: %s; family keys: qf-replay --list-keys",
                           arg, QFT_CHAIN_KEYS);
            if (n_settings == (int)(sizeof settings / sizeof settings[0]))
                return die(2, "too many options");
            setting *s = &settings[n_settings++];
            s->option = argv[i - (eq ? 0 : 1)];
            int w = generic ? snprintf(s->kv, sizeof s->kv, "%s", value)
                            : snprintf(s->kv, sizeof s->kv, "%s=%s", name, value);
            if (w < 0 || (size_t)w >= sizeof s->kv) return die(2, "value of %s too long", arg);
            if (generic && !strchr(s->kv, '='))
                return die(2, "--set needs KEY=VALUE, not '%s'", value);
            for (char *c = s->kv; *c && *c != '='; c++) /* --set trace-weights=... too */
                *c = *c == '-' ? '_' : *c;
        }
    }
    if (!capture) {
        usage(stderr);
        return die(2, "no capture given");
    }

    /* settings: family defaults, then the --config text, then the options */
    qf_family family = QF_FILTER_NONE;
    if (filter_name && qf_family_from_name(filter_name, &family) != QF_OK)
        return die(2, "unknown filter '%s' (see --list-filters)", filter_name);
    qf_config config;
    qf_config_defaults(&config, family);
    if (config_path) {
        char msg[600];
        if (read_config(config_path, config_text, sizeof config_text, msg, sizeof msg) != 0)
            return die(1, "%s", msg);
        size_t pos = 0;
        if (qf_config_parse(&config, config_text, &pos) != QF_OK) {
            long line = 1;
            for (size_t k = 0; k < pos && config_text[k]; k++)
                line += config_text[k] == '\n';
            size_t n = strcspn(config_text + pos, " \t\r\n");
            return die(1, "%s:%ld: invalid setting '%.*s'", config_path, line, n > 60 ? 60 : (int)n,
                       config_text + pos);
        }
        if (filter_name && config.family != family)
            return die(2, "--filter %s conflicts with the family named in %s", filter_name,
                       config_path);
    }
    for (int k = 0; k < n_settings; k++) {
        char kv[sizeof settings[k].kv];
        memcpy(kv, settings[k].kv, sizeof kv);
        char *eq = strchr(kv, '=');
        *eq = '\0';
        if (qf_config_set(&config, kv, eq + 1) != QF_OK) {
            const char *fam = qf_family_name(config.family);
            if (qft_is_key(fam, kv))
                return die(2, "invalid setting %s=%s for filter %s (from %s): bad value for key %s",
                           kv, eq + 1, fam, settings[k].option, kv);
            const char *keys = qft_family_keys(fam);
            return die(2,
                       "invalid setting %s=%s for filter %s (from %s): unknown key '%s'; keys of "
                       "%s: %s; chain keys: %s; families: %s",
                       kv, eq + 1, fam, settings[k].option, kv, fam,
                       keys && *keys ? keys : "(none)", QFT_CHAIN_KEYS, QFT_FAMILIES);
        }
    }
    static qf_chain chain;
    static qf_fx_chain fx_chain;
    qf_status st = fixed ? qf_fx_chain_init(&fx_chain, &config) : qf_chain_init(&chain, &config);
    if (st != QF_OK)
        return die(2, "invalid settings for filter %s%s (%s)", qf_family_name(config.family),
                   fixed ? " in fixed point" : "", qf_status_str(st));

    static qfc_reader reader;
    if (qfc_open(&reader, capture, format) != 0) return die(1, "%s", qfc_error(&reader));
    setvbuf(stdout, out_buf, _IOFBF, sizeof out_buf);

    /* the default device: the first QFT_MOVE_WINDOW records are read ahead
     * (and kept) for the rule of tool_common.h */
    static qfc_record window[QFT_MOVE_WINDOW];
    int n_window = 0, got = 1;
    qft_motion motion;
    memset(&motion, 0, sizeof motion);
    while (n_window < (device < 0 ? QFT_MOVE_WINDOW : 1) &&
           (got = qfc_next(&reader, &window[n_window])) > 0)
        qft_motion_add(&motion, &window[n_window++]);
    if (device < 0) device = qft_motion_device(&motion);
    int has_p = 0;
    if (n_window > 0) {
        if (device >= window[0].ndev) {
            qfc_close(&reader);
            return die(1, "--device %ld: the capture has fewer devices", device);
        }
        has_p = window[0].dev[device].has_p;
    }
    qfo_csv_header(stdout, has_p);
    qfc_record rec;
    for (int k = 0; k < n_window || got > 0; k++) {
        if (k >= n_window) {
            got = qfc_next(&reader, &rec);
            if (got <= 0) break;
        }
        const qfc_record *r = k < n_window ? &window[k] : &rec;
        qf_sample in;
        in.t_ns = r->t_ns;
        in.q = r->dev[device].q;
        in.p = r->dev[device].p;
        in.flags = has_p ? QF_SAMPLE_POSITION : 0u;
        qf_pose out;
        st =
            fixed ? qf_fx_chain_step_float(&fx_chain, &in, &out) : qf_chain_step(&chain, &in, &out);
        if (qf_status_is_error(st)) {
            qfc_close(&reader);
            return die(1, "filter error %s", qf_status_str(st));
        }
        qfo_csv_row(stdout, r->t_ns, &out, st, has_p);
    }
    qfc_close(&reader);
    if (got < 0) {
        fflush(stdout);
        return die(1, "%s", qfc_error(&reader));
    }
    if (fflush(stdout) != 0 || ferror(stdout)) return die(1, "write error on stdout");
    return 0;
}
