/* SPDX-License-Identifier: MIT */
#include "counter.h"

#define REG(addr)  (*(volatile uint32_t *)(addr))
#define DEMCR      REG(0xE000EDFCu)
#define DWT_CTRL   REG(0xE0001000u)
#define DWT_CYCCNT REG(0xE0001004u)
#define SYST_CSR   REG(0xE000E010u)
#define SYST_RVR   REG(0xE000E014u)
#define SYST_CVR   REG(0xE000E018u)

#define NOP_BLOCK 1000

/* Calibration targets: out of line so the measured call matches the
 * measured filter step (a bl and a bx lr around the body). */
__attribute__((noinline)) static void empty_call(void) { __asm__ volatile("" ::: "memory"); }

__attribute__((noinline)) static void nop_block(void)
{
    __asm__ volatile(".rept 1000\n\tnop\n\t.endr" ::: "memory");
}

uint32_t qfp_counter_now(const qfp_counter *c)
{
    if (c->kind == QFP_COUNTER_DWT) return DWT_CYCCNT;
    /* SysTick counts down; invert so that readings increase */
    return SYST_RVR - SYST_CVR;
}

static uint32_t ticks_of(const qfp_counter *c, void (*fn)(void))
{
    uint32_t t0 = qfp_counter_now(c);
    fn();
    uint32_t t1 = qfp_counter_now(c);
    return (t1 - t0) & c->mask;
}

static int dwt_running(void)
{
#if defined(__ARM_ARCH_7M__) || defined(__ARM_ARCH_7EM__)
    DEMCR |= 1u << 24; /* TRCENA */
    DWT_CYCCNT = 0u;
    DWT_CTRL |= 1u; /* CYCCNTENA */
    uint32_t a = DWT_CYCCNT;
    __asm__ volatile("nop\n\tnop\n\tnop\n\tnop" ::: "memory");
    uint32_t b = DWT_CYCCNT;
    return b != a;
#else
    return 0; /* ARMv6-M has no cycle counter */
#endif
}

void qfp_counter_init(qfp_counter *c)
{
    if (dwt_running()) {
        c->kind = QFP_COUNTER_DWT;
        c->mask = 0xFFFFFFFFu;
    } else {
        c->kind = QFP_COUNTER_SYSTICK;
        c->mask = 0xFFFFFFu;
        SYST_CSR = 0u;
        SYST_RVR = 0xFFFFFFu;
        SYST_CVR = 0u;   /* any write clears the current value */
        SYST_CSR = 0x5u; /* enable, processor clock, no interrupt */
    }
    /* Take the minimum of a few runs: the first may include a
     * translation-block boundary or a cache fill on real hardware. */
    uint32_t empty = 0xFFFFFFFFu, nops = 0xFFFFFFFFu;
    for (int k = 0; k < 4; k++) {
        uint32_t e = ticks_of(c, empty_call), n = ticks_of(c, nop_block);
        if (e < empty) empty = e;
        if (n < nops) nops = n;
    }
    c->overhead_ticks = empty;
    c->ticks_per_1000 = nops - empty;
}

uint32_t qfp_counter_to_units(const qfp_counter *c, uint32_t start, uint32_t end)
{
    uint32_t ticks = (end - start) & c->mask;
    ticks = ticks > c->overhead_ticks ? ticks - c->overhead_ticks : 0u;
    /* round to nearest: ticks * NOP_BLOCK / ticks_per_1000 */
    uint64_t num = (uint64_t)ticks * NOP_BLOCK + c->ticks_per_1000 / 2u;
    return c->ticks_per_1000 ? (uint32_t)(num / c->ticks_per_1000) : ticks;
}
