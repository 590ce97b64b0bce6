/* SPDX-License-Identifier: MIT */
/*
 * Cycle/instruction counter for the profiling firmware.
 *
 * Real ARMv7-M boards: DWT->CYCCNT (core cycles). QEMU does not emulate the
 * DWT (CYCCNT reads 0) and ARMv6-M has none, so we fall back to SysTick on
 * the processor clock. Under `qemu -icount shift=N` the virtual clock runs
 * 2^N ns per instruction, so SysTick ticks are a fixed multiple of retired
 * instructions; qfp_counter_calibrate() measures that multiple with a block
 * of NOPs and the cost of an empty call pair, and qfp_counter_to_units()
 * converts ticks to instructions (QEMU) or cycles (DWT).
 */
#ifndef QFP_COUNTER_H
#define QFP_COUNTER_H

#include <stdint.h>

typedef enum qfp_counter_kind { QFP_COUNTER_DWT, QFP_COUNTER_SYSTICK } qfp_counter_kind;

typedef struct qfp_counter {
    qfp_counter_kind kind;
    uint32_t mask;           /* counter width: 0xFFFFFFFF (DWT), 0xFFFFFF (SysTick) */
    uint32_t overhead_ticks; /* an empty call between two reads */
    uint32_t ticks_per_1000; /* ticks per 1000 NOPs (1000: DWT on a 1-CPI core) */
} qfp_counter;

/* Start the best available counter and calibrate it. */
void qfp_counter_init(qfp_counter *c);
/* Raw reading, increasing (modulo mask + 1). */
uint32_t qfp_counter_now(const qfp_counter *c);
/* Ticks between two readings around a call, converted to instructions
 * (cycles with DWT) inside the call: the empty-call overhead removed. */
uint32_t qfp_counter_to_units(const qfp_counter *c, uint32_t start, uint32_t end);

#endif
