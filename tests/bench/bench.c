/* SPDX-License-Identifier: MIT */
/*
 * qfilter benchmark: every family of qfilter/families.def (with its defaults)
 * plus a few non-default chains, over one deterministic synthetic hand-like
 * rotation stream with tracker noise.
 *
 *   bench --list                     one line per configuration:
 *                                    "index<TAB>step functions<TAB>settings"
 *   bench --count N --config INDEX   run N steps of one configuration (the
 *                                    workload callgrind measures)
 *   bench --time N [--ir FILE] [--json FILE]
 *                                    ns/sample, median of 5 runs of N samples
 *                                    each, and print the table; FILE holds
 *                                    "index instructions_per_step" lines
 *
 * tests/bench/run_bench.sh drives it (make bench). Timing uses
 * clock_gettime(CLOCK_MONOTONIC); on a shared machine the figures are
 * indicative only, the callgrind instruction counts are exact.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "qfilter/qfilter.h"

#define RUNS    5
#define RATE_HZ 120.0

/* non-default chains measured as well, if their family is registered */
static const char *const extra_configs[] = {
    "spfir predict=2 trace=5", "kalman model=ca",
    /* the shape qf-tune fits (4 knots x 15 offsets, speed lag 1); the cost does
     * not depend on the weight values */
    "adaptive knots=0.1,0.3,0.6,1 weights0=1,0,0,0,0,0,0,0,0,0,0,0,0,0,0 "
    "weights1=1,0,0,0,0,0,0,0,0,0,0,0,0,0,0"
    " weights2=1,0,0,0,0,0,0,0,0,0,0,0,0,0,0 weights3=1,0,0,0,0,0,0,0,0,0,0,0,0,0,0 speed_window=4 "
    "speed_lag=1",
    /* the same in the incremental form (the one qf-tune writes) */
    "adaptive knots=0.1,0.3,0.6,1 weights0=1,0,0,0,0,0,0,0,0,0,0,0,0,0,0 "
    "weights1=1,0,0,0,0,0,0,0,0,0,0,0,0,0,0"
    " weights2=1,0,0,0,0,0,0,0,0,0,0,0,0,0,0 weights3=1,0,0,0,0,0,0,0,0,0,0,0,0,0,0 speed_window=4 "
    "speed_lag=1 form=incremental"};

static const size_t family_bytes[] = {
#define QF_FAMILY(name, NAME) sizeof(qf_##name),
#include "qfilter/families.def"
#undef QF_FAMILY
};
static const char *const family_step[] = {
#define QF_FAMILY(name, NAME) "qf_" #name "_step",
#include "qfilter/families.def"
#undef QF_FAMILY
};

#define MAX_CONFIGS (QF_FILTER_COUNT + (int)(sizeof extra_configs / sizeof extra_configs[0]))

typedef struct bench_config {
    char text[256];
    qf_config config;
} bench_config;

static int n_configs;
static bench_config configs[MAX_CONFIGS];

static void collect_configs(void)
{
    for (int f = 0; qf_family_name((qf_family)f); f++) {
        bench_config *b = &configs[n_configs];
        snprintf(b->text, sizeof b->text, "%s", qf_family_name((qf_family)f));
        qf_config_defaults(&b->config, QF_FILTER_NONE);
        if (qf_config_parse(&b->config, b->text, NULL) == QF_OK) n_configs++;
    }
    for (size_t i = 0; i < sizeof extra_configs / sizeof extra_configs[0]; i++) {
        bench_config *b = &configs[n_configs];
        snprintf(b->text, sizeof b->text, "%s", extra_configs[i]);
        qf_config_defaults(&b->config, QF_FILTER_NONE);
        /* a family not merged into this branch yet is simply absent */
        if (qf_config_parse(&b->config, b->text, NULL) == QF_OK) n_configs++;
    }
}

static size_t instance_bytes(const bench_config *b)
{
    return family_bytes[b->config.family] + (b->config.predict ? sizeof(qf_predict) : 0);
}

/* xorshift64*: deterministic noise */
static double uniform(uint64_t *s)
{
    uint64_t x = *s;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    *s = x;
    return (double)((x * 2685821657736338717ull) >> 11) / 9007199254740992.0;
}

static double gauss(uint64_t *s)
{
    double u = uniform(s) + 1e-300, v = uniform(s);
    return sqrt(-2.0 * log(u)) * cos(6.283185307179586 * v);
}

/* A hand-like motion: three incommensurate sinusoids per axis (0.2–2.3 Hz,
 * peak rates of a few rad/s) as a rotation vector, 0.2° RMS noise per axis,
 * 120 Hz with ±0.5 ms timestamp jitter. */
static void make_stream(qf_sample *s, long n)
{
    uint64_t rng = 0x9E3779B97F4A7C15ull;
    for (long i = 0; i < n; i++) {
        double t = (double)i / RATE_HZ;
        double r[3];
        r[0] = 0.6 * sin(1.3 * t) + 0.25 * sin(4.1 * t + 0.5) + 0.05 * sin(14.3 * t);
        r[1] = 0.5 * sin(0.9 * t + 1.0) + 0.2 * sin(5.3 * t + 2.0) + 0.04 * sin(11.0 * t);
        r[2] = 0.4 * sin(1.7 * t + 2.0) + 0.15 * sin(3.1 * t + 0.3) + 0.03 * sin(9.7 * t);
        const double noise = 0.2 * 3.14159265358979 / 180.0;
        for (int k = 0; k < 3; k++)
            r[k] += noise * gauss(&rng);
        double a = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
        double k = a > 1e-12 ? sin(0.5 * a) / a : 0.5;
        s[i].t_ns = (int64_t)(t * 1e9) + (int64_t)((uniform(&rng) - 0.5) * 1e6);
        s[i].q.w = (float)cos(0.5 * a);
        s[i].q.x = (float)(k * r[0]);
        s[i].q.y = (float)(k * r[1]);
        s[i].q.z = (float)(k * r[2]);
        s[i].p.x = s[i].p.y = s[i].p.z = 0.0f;
        s[i].flags = 0;
    }
}

static qf_chain chain;

static double run_once(const bench_config *b, const qf_sample *s, long n, double *checksum)
{
    if (qf_chain_init(&chain, &b->config) != QF_OK) return -1.0;
    qf_pose out;
    double sum = 0.0;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long i = 0; i < n; i++) {
        qf_chain_step(&chain, &s[i], &out);
        sum += out.q.w;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    *checksum += sum;
    return ((double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec)) / (double)n;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static qf_sample *alloc_stream(long n)
{
    qf_sample *s = malloc((size_t)n * sizeof *s);
    if (!s) {
        fprintf(stderr, "bench: out of memory for %ld samples\n", n);
        exit(1);
    }
    make_stream(s, n);
    return s;
}

static int cmd_list(void)
{
    for (int i = 0; i < n_configs; i++) {
        printf("%d\t%s", i, family_step[configs[i].config.family]);
        if (configs[i].config.predict) printf(",qf_predict_step");
        printf("\t%s\n", configs[i].text);
    }
    return 0;
}

static int cmd_count(long n, int index)
{
    if (index < 0 || index >= n_configs) return 2;
    qf_sample *s = alloc_stream(n);
    double checksum = 0.0;
    int ok = run_once(&configs[index], s, n, &checksum) >= 0.0;
    free(s);
    printf("%s: %ld steps, checksum %.6f\n", configs[index].text, n, checksum);
    return ok ? 0 : 1;
}

static int cmd_time(long n, const char *ir_file, const char *json_file)
{
    double ir[MAX_CONFIGS];
    for (int i = 0; i < n_configs; i++)
        ir[i] = -1.0;
    if (ir_file) {
        FILE *fp = fopen(ir_file, "r");
        int idx;
        double v;
        while (fp && fscanf(fp, "%d %lf", &idx, &v) == 2)
            if (idx >= 0 && idx < n_configs) ir[idx] = v;
        if (fp) fclose(fp);
    }
    qf_sample *s = alloc_stream(n);
    double ns[MAX_CONFIGS], checksum = 0.0;
    for (int i = 0; i < n_configs; i++) {
        double t[RUNS];
        for (int r = 0; r < RUNS; r++)
            t[r] = run_once(&configs[i], s, n, &checksum);
        qsort(t, RUNS, sizeof t[0], cmp_double);
        ns[i] = t[RUNS / 2];
    }
    free(s);

    printf("%-28s %14s %11s %15s\n", "filter", "instr/step", "ns/sample", "instance bytes");
    for (int i = 0; i < n_configs; i++) {
        char irs[32];
        if (ir[i] >= 0.0)
            snprintf(irs, sizeof irs, "%.1f", ir[i]);
        else
            snprintf(irs, sizeof irs, "-");
        printf("%-28s %14s %11.1f %15zu\n", configs[i].text, irs, ns[i],
               instance_bytes(&configs[i]));
    }
    printf("(%ld samples at %.0f Hz, median of %d runs; instructions: callgrind, mean over the "
           "callgrind run; checksum %.3f)\n",
           n, RATE_HZ, RUNS, checksum);

    if (json_file) {
        FILE *fp = fopen(json_file, "w");
        if (!fp) {
            perror(json_file);
            return 1;
        }
        fprintf(fp, "{\n  \"samples\": %ld,\n  \"runs\": %d,\n  \"filters\": [\n", n, RUNS);
        for (int i = 0; i < n_configs; i++) {
            fprintf(fp, "    {\"filter\": \"%s\", \"step\": \"%s\", ", configs[i].text,
                    family_step[configs[i].config.family]);
            if (ir[i] >= 0.0)
                fprintf(fp, "\"instructions_per_step\": %.2f, ", ir[i]);
            else
                fprintf(fp, "\"instructions_per_step\": null, ");
            fprintf(fp, "\"ns_per_sample\": %.2f, \"instance_bytes\": %zu}%s\n", ns[i],
                    instance_bytes(&configs[i]), i + 1 < n_configs ? "," : "");
        }
        fprintf(fp, "  ]\n}\n");
        fclose(fp);
    }
    return 0;
}

static void usage(void)
{
    fprintf(stderr, "usage: bench --list | --count N --config INDEX | --time N [--ir FILE] "
                    "[--json FILE]\n");
    exit(2);
}

int main(int argc, char **argv)
{
    collect_configs();
    long n = 0;
    int index = -1, mode = 0;
    const char *ir_file = NULL, *json_file = NULL;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--list"))
            mode = 'l';
        else if (!strcmp(argv[i], "--count") && i + 1 < argc)
            mode = 'c', n = atol(argv[++i]);
        else if (!strcmp(argv[i], "--time") && i + 1 < argc)
            mode = 't', n = atol(argv[++i]);
        else if (!strcmp(argv[i], "--config") && i + 1 < argc)
            index = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--ir") && i + 1 < argc)
            ir_file = argv[++i];
        else if (!strcmp(argv[i], "--json") && i + 1 < argc)
            json_file = argv[++i];
        else
            usage();
    }
    if (mode == 'l') return cmd_list();
    if (n <= 0) usage();
    if (mode == 'c') return cmd_count(n, index);
    if (mode == 't') return cmd_time(n, ir_file, json_file);
    usage();
    return 2;
}
