/* SPDX-License-Identifier: MIT */
/*
 * Vector table and reset handler of the device firmware: the core
 * exceptions of port/cortex-m/startup.c plus the first 32 device
 * interrupts, each a weak alias of a handler that stops the firmware, so a
 * board defines only the handlers it enables (qfd_irqN_handler).
 * Reset: FPU on (M4F/M7), .data copied, .bss zeroed, semihosting opened,
 * exit(main()).
 */
#include <stdint.h>
#include <stdlib.h>

extern uint32_t __data_load__[], __data_start__[], __data_end__[];
extern uint32_t __bss_start__[], __bss_end__[], __stack_top__[];
extern void initialise_monitor_handles(void);
int main(void);

void Reset_Handler(void);
void qfd_fault_handler(void);

/* Semihosting SYS_EXIT_EXTENDED without library state (a fault may have
 * hit inside newlib). */
static void semihost_exit(uint32_t code)
{
    volatile uint32_t block[2] = {0x20026u /* ADP_Stopped_ApplicationExit */, code};
    register uint32_t r0 __asm__("r0") = 0x20u;
    register volatile uint32_t *r1 __asm__("r1") = block;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    for (;;) {}
}

void qfd_fault_handler(void) { semihost_exit(100u); }

#define WEAK_IRQ(n)                                                                                \
    void qfd_irq##n##_handler(void) __attribute__((weak, alias("qfd_fault_handler")))
void qfd_systick_handler(void) __attribute__((weak, alias("qfd_fault_handler")));
WEAK_IRQ(0);
WEAK_IRQ(1);
WEAK_IRQ(2);
WEAK_IRQ(3);
WEAK_IRQ(4);
WEAK_IRQ(5);
WEAK_IRQ(6);
WEAK_IRQ(7);
WEAK_IRQ(8);
WEAK_IRQ(9);
WEAK_IRQ(10);
WEAK_IRQ(11);
WEAK_IRQ(12);
WEAK_IRQ(13);
WEAK_IRQ(14);
WEAK_IRQ(15);
WEAK_IRQ(16);
WEAK_IRQ(17);
WEAK_IRQ(18);
WEAK_IRQ(19);
WEAK_IRQ(20);
WEAK_IRQ(21);
WEAK_IRQ(22);
WEAK_IRQ(23);
WEAK_IRQ(24);
WEAK_IRQ(25);
WEAK_IRQ(26);
WEAK_IRQ(27);
WEAK_IRQ(28);
WEAK_IRQ(29);
WEAK_IRQ(30);
WEAK_IRQ(31);

typedef union vector {
    void (*handler)(void);
    uint32_t *stack;
} vector;

#define IRQ(n)                                                                                     \
    {                                                                                              \
        qfd_irq##n##_handler                                                                       \
    }
__attribute__((section(".vectors"), used)) static const vector vector_table[16 + 32] = {
    {.stack = __stack_top__},
    {Reset_Handler},
    {qfd_fault_handler}, /* NMI */
    {qfd_fault_handler}, /* HardFault */
    {qfd_fault_handler}, /* MemManage */
    {qfd_fault_handler}, /* BusFault */
    {qfd_fault_handler}, /* UsageFault */
    {0},
    {0},
    {0},
    {0},
    {qfd_fault_handler}, /* SVCall */
    {qfd_fault_handler}, /* DebugMonitor */
    {0},
    {qfd_fault_handler},   /* PendSV */
    {qfd_systick_handler}, /* SysTick: the device loop's time base (device.c) */
    IRQ(0),
    IRQ(1),
    IRQ(2),
    IRQ(3),
    IRQ(4),
    IRQ(5),
    IRQ(6),
    IRQ(7),
    IRQ(8),
    IRQ(9),
    IRQ(10),
    IRQ(11),
    IRQ(12),
    IRQ(13),
    IRQ(14),
    IRQ(15),
    IRQ(16),
    IRQ(17),
    IRQ(18),
    IRQ(19),
    IRQ(20),
    IRQ(21),
    IRQ(22),
    IRQ(23),
    IRQ(24),
    IRQ(25),
    IRQ(26),
    IRQ(27),
    IRQ(28),
    IRQ(29),
    IRQ(30),
    IRQ(31),
};

void Reset_Handler(void)
{
#if defined(__ARM_FP)
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20; /* CPACR: CP10, CP11 full access */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
#endif
    const uintptr_t data_words = ((uintptr_t)__data_end__ - (uintptr_t)__data_start__) / 4u;
    for (uintptr_t k = 0; k < data_words; k++)
        __data_start__[k] = __data_load__[k];
    const uintptr_t bss_words = ((uintptr_t)__bss_end__ - (uintptr_t)__bss_start__) / 4u;
    for (uintptr_t k = 0; k < bss_words; k++)
        __bss_start__[k] = 0u;
    initialise_monitor_handles();
    exit(main());
}
