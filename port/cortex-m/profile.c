/* SPDX-License-Identifier: MIT */
/*
 * Profiling firmware: runs every filter of qfp_filters (built through the
 * chain API, as every other user does) over the bundled input sequence and
 * prints, per filter, min/mean/max instructions per qf_chain_step (cycles
 * on boards with a DWT cycle counter), the checksum of its outputs next to
 * the host build's for the same input, the steps whose tag differs from the
 * host's, the RAM of one instance and the deepest stack of a step.
 *
 * Exit code (QEMU passes it through): 0 all good; bit 0 a filter's worst
 * case exceeded its bound (bounds.txt); bit 1 output parity with the host
 * failed (the output stream is not bit-identical: a different checksum or
 * a different step tag); bit 2 a setup error. Families not registered in
 * this build are skipped.
 *
 * Everything printed is an integer: newlib-nano's printf has no float
 * support, and pulling it in would link double-precision code.
 */
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "counter.h"
#include "profile_data.h"
#include "profile_fx.h"

#ifndef QFP_TARGET
#define QFP_TARGET "unknown"
#endif
#ifndef QFP_OPT
#define QFP_OPT "unknown"
#endif

#define STACK_PAINT 0x5AC4C0DEu

#define EXIT_BOUND  1
#define EXIT_PARITY 2
#define EXIT_SETUP  4

extern uint32_t __stack_limit__[], __stack_top__[];
extern char end[];                       /* first byte after .bss: the heap starts here */
extern void *_sbrk(ptrdiff_t increment); /* newlib's (rdimon) heap break */

/* Lowest stack word found written since main painted the free stack: the
 * deepest use of the whole run (set-up, printf and steps), which sizes the
 * linker scripts' STACK_SIZE (the micro:bit's 16 KiB of RAM are tight). */
static const uint32_t *stack_low = __stack_top__;

static void note_stack_low(const uint32_t *top)
{
    const uint32_t *w = __stack_limit__;
    while (w < top && *w == STACK_PAINT)
        w++;
    if (w < stack_low) stack_low = w;
}

static inline __attribute__((always_inline)) uint32_t *stack_pointer(void)
{
    uint32_t *sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    return sp;
}

/* the float and the fixed-point chain share the storage (16 KiB of RAM on
 * the micro:bit) */
static union {
    qf_chain f;
    qf_fx_chain fx;
} chains;
#define chain chains.f

/* Bytes of one instance of a family's filter (what a user of the typed API
 * allocates); the chain union holds the largest family. */
static size_t family_size(qf_family family)
{
    switch (family) {
#define QF_FAMILY(name, NAME)                                                                      \
    case QF_FILTER_##NAME:                                                                         \
        return sizeof(qf_##name);
#include "qfilter/families.def"
#undef QF_FAMILY
    default:
        return 0;
    }
}

static const qfp_bound *find_bound(const char *filter)
{
    for (const qfp_bound *b = qfp_bounds; b->target; b++)
        if (!strcmp(b->target, QFP_TARGET) && !strcmp(b->opt, QFP_OPT) &&
            !strcmp(b->filter, filter))
            return b;
    return NULL;
}

/* Deepest stack below the caller's frame across a whole run of the filter:
 * paint the free stack, run every step, find the lowest overwritten word.
 * A separate pass so that the parity work (checksum, step tags) of the
 * timed pass cannot dirty the paint. Only this function's own (small, fixed)
 * frame lies between `top` and qf_chain_step's frame. */
__attribute__((noinline)) static uint32_t measure_stack(const qf_config *cfg, int fx,
                                                        const qfp_counter *counter)
{
    uint32_t *top = stack_pointer();
    note_stack_low(top); /* before this paint erases the evidence */
    if (fx)
        qf_fx_chain_init(&chains.fx, cfg);
    else
        qf_chain_init(&chain, cfg); /* before the paint: it copies a whole config */
    for (volatile uint32_t *w = __stack_limit__; w < top - 8; w++)
        *w = STACK_PAINT;
    qf_pose out;
    for (unsigned i = 0; i < qfp_input_count; i++) {
        if (fx) {
            uint32_t units;
            qfp_fx_step(&chains.fx, counter, i, &out, &units);
        } else {
            qf_chain_step(&chain, &qfp_input[i], &out);
        }
    }
    const uint32_t *w = __stack_limit__;
    while (w < top && *w == STACK_PAINT)
        w++;
    return (uint32_t)((const char *)top - (const char *)w);
}

int main(void)
{
    /* unbuffered: no 1 KiB stdio buffer on the heap (the micro:bit's RAM is
     * tight: microbit.ld); the output only comes between measurements */
    setvbuf(stdout, NULL, _IONBF, 0);
    for (volatile uint32_t *w = __stack_limit__, *top = stack_pointer() - 8; w < top; w++)
        *w = STACK_PAINT;
    qfp_counter counter;
    qfp_counter_init(&counter);
    int exit_code = 0;
    printf("target %s opt %s counter %s ticks_per_1000 %lu overhead_ticks %lu samples %u "
           "chain_bytes %u\n",
           QFP_TARGET, QFP_OPT, counter.kind == QFP_COUNTER_DWT ? "dwt" : "systick",
           (unsigned long)counter.ticks_per_1000, (unsigned long)counter.overhead_ticks,
           qfp_input_count, (unsigned)sizeof(qf_chain));
    for (unsigned f = 0; f < qfp_filter_count; f++) {
        const char *name = qfp_filters[f].name;
        const qfp_reference *ref = &qfp_references[f];
        qf_config cfg;
        qf_config_defaults(&cfg, QF_FILTER_NONE);
        if (qf_config_parse(&cfg, qfp_filters[f].spec, NULL) != QF_OK) {
            printf("skip %s family not in this build\n", name);
            continue;
        }
        const int fx = qfp_filter_is_fx(f);
        const qf_status init =
            fx ? qf_fx_chain_init(&chains.fx, &cfg) : qf_chain_init(&chain, &cfg);
        if (init != QF_OK || !ref->present) {
            printf("error %s %s\n", name, ref->present ? "qf_chain_init" : "no host reference");
            exit_code |= EXIT_SETUP;
            continue;
        }
        uint32_t lo = 0xFFFFFFFFu, hi = 0;
        uint64_t sum = 0;
        unsigned timed = 0;
        uint32_t checksum = QFP_CHECKSUM_INIT;
        unsigned status_mismatch = 0, tag_mismatch = 0;
        long first_mismatch = -1;
        for (unsigned i = 0; i < qfp_input_count; i++) {
            qf_pose out;
            uint32_t units;
            qf_status st;
            if (fx) {
                st = qfp_fx_step(&chains.fx, &counter, i, &out, &units);
            } else {
                uint32_t t0 = qfp_counter_now(&counter);
                st = qf_chain_step(&chain, &qfp_input[i], &out);
                uint32_t t1 = qfp_counter_now(&counter);
                units = qfp_counter_to_units(&counter, t0, t1);
            }
            if (units != QFP_UNTIMED) {
                if (units < lo) lo = units;
                if (units > hi) hi = units;
                sum += units;
                timed++;
            }
            checksum = qfp_checksum(checksum, st, &out);
            const uint16_t tag = qfp_step_tag(st, &out), host_tag = ref->tags[i];
            if (QFP_TAG_STATUS(tag) != QFP_TAG_STATUS(host_tag)) status_mismatch++;
            if (tag != host_tag) {
                tag_mismatch++;
                if (first_mismatch < 0) first_mismatch = (long)i;
            }
        }
        uint32_t stack = measure_stack(&cfg, fx, &counter);
        size_t ram = fx ? qfp_fx_ram(&cfg)
                        : family_size(cfg.family) + (cfg.predict ? sizeof(qf_predict) : 0u);
        const qfp_bound *b = find_bound(name);
        int over = b && hi > b->max_units;
        /* bit-exact or failed: no tolerance (a single flipped output bit
         * changes the checksum, see qfp_checksum) */
        const int bitexact = checksum == ref->checksum;
        const int parity_bad = !bitexact || tag_mismatch;
        if (over) exit_code |= EXIT_BOUND;
        if (parity_bad) exit_code |= EXIT_PARITY;
        printf("filter %s family %s steps %u min %lu mean_x10 %lu max %lu bound %lu checksum "
               "0x%08lx host_checksum 0x%08lx bitexact %d status_mismatch %u tag_mismatch %u "
               "first_mismatch %ld ram %u stack %lu verdict %s\n",
               name, qf_family_name(cfg.family), timed, (unsigned long)lo,
               (unsigned long)(timed ? sum * 10u / timed : 0u), (unsigned long)hi,
               (unsigned long)(b ? b->max_units : 0u), (unsigned long)checksum,
               (unsigned long)ref->checksum, bitexact, status_mismatch, tag_mismatch,
               first_mismatch, (unsigned)ram, (unsigned long)stack,
               over         ? "over_bound"
               : parity_bad ? "parity_fail"
               : b          ? "ok"
                            : "no_bound");
    }
    /* the RAM the linker scripts reserve (STACK_SIZE, HEAP_SIZE) must hold
     * what the whole run used: stack from the paint, heap from the break */
    note_stack_low(stack_pointer());
    const uint32_t stack_peak = (uint32_t)((const char *)__stack_top__ - (const char *)stack_low);
    const uint32_t stack_size =
        (uint32_t)((const char *)__stack_top__ - (const char *)__stack_limit__);
    const char *heap_break = _sbrk(0);
    if (stack_low == __stack_limit__ || heap_break > (const char *)__stack_limit__) {
        printf("error memory: the stack or the heap outgrew its reservation\n");
        exit_code |= EXIT_SETUP;
    }
    printf("memory stack_peak %lu stack_size %lu heap_used %lu heap_room %lu\n",
           (unsigned long)stack_peak, (unsigned long)stack_size, (unsigned long)(heap_break - end),
           (unsigned long)((const char *)__stack_limit__ - end));
    printf("exit %d\n", exit_code);
    return exit_code;
}
