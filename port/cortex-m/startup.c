/* SPDX-License-Identifier: MIT */
/*
 * Minimal Cortex-M startup for the qfilter firmware (QEMU mps2-an385/386/500,
 * micro:bit, and real boards with the same memory map). newlib's rdimon crt0
 * has no vector table, so we provide one: the reset handler enables the FPU
 * (M4F/M7), copies .data, zeroes .bss, opens the semihosting handles and
 * runs exit(main()) so the guest's exit code becomes QEMU's exit code.
 */
#include <stdint.h>
#include <stdlib.h>

extern uint32_t __data_load__[], __data_start__[], __data_end__[];
extern uint32_t __bss_start__[], __bss_end__[], __stack_top__[];
extern void initialise_monitor_handles(void);
int main(void);

void Reset_Handler(void);
void Fault_Handler(void);

typedef union vector {
    void (*handler)(void);
    uint32_t *stack;
} vector;

/* The first 16 entries (ARMv6-M and ARMv7-M core exceptions); nothing here
 * uses interrupts, so no device vectors follow. */
__attribute__((section(".vectors"), used)) static const vector vector_table[16] = {
    {.stack = __stack_top__},
    {Reset_Handler},
    {Fault_Handler}, /* NMI */
    {Fault_Handler}, /* HardFault */
    {Fault_Handler}, /* MemManage */
    {Fault_Handler}, /* BusFault */
    {Fault_Handler}, /* UsageFault */
    {0},
    {0},
    {0},
    {0},
    {Fault_Handler}, /* SVCall */
    {Fault_Handler}, /* DebugMonitor */
    {0},
    {Fault_Handler}, /* PendSV */
    {Fault_Handler}, /* SysTick (never enabled as an interrupt) */
};

/* Semihosting SYS_EXIT_EXTENDED without any library state: a fault may
 * have hit inside newlib, so the fault path must not call back into it. */
static void semihost_exit(uint32_t code)
{
    volatile uint32_t block[2] = {0x20026u /* ADP_Stopped_ApplicationExit */, code};
    register uint32_t r0 __asm__("r0") = 0x20u;
    register volatile uint32_t *r1 __asm__("r1") = block;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    for (;;) {}
}

void Fault_Handler(void) { semihost_exit(100u); }

void Reset_Handler(void)
{
#if defined(__ARM_FP)
    /* CPACR: full access to CP10 and CP11 (the FPU) before any FP instruction */
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
#endif
    /* Linker symbols are distinct objects to C, so walk them as addresses. */
    const uintptr_t data_words = ((uintptr_t)__data_end__ - (uintptr_t)__data_start__) / 4u;
    for (uintptr_t k = 0; k < data_words; k++)
        __data_start__[k] = __data_load__[k];
    const uintptr_t bss_words = ((uintptr_t)__bss_end__ - (uintptr_t)__bss_start__) / 4u;
    for (uintptr_t k = 0; k < bss_words; k++)
        __bss_start__[k] = 0u;
    initialise_monitor_handles();
    exit(main());
}
