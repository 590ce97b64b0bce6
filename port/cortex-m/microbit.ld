/* SPDX-License-Identifier: MIT */
/* QEMU microbit: nRF51822 (Cortex-M0; the firmware is built for the M0+,
 * which has the same ARMv6-M instruction set): 256K flash, 16K RAM. */
MEMORY
{
    FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 256K
    RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 16K
}
/* 16K of RAM: .data + .bss (the profiled chain: 11.2K), the heap, the
 * stack. Measured by the firmware over a whole run (its "memory" line,
 * checked there): heap 0.4K (stdout is unbuffered), stack 2.0K deepest, in
 * set-up (main, qf_config_parse and qf_chain_init each hold a whole
 * qf_config; a step alone stays under 1K). The explicit-knots adaptive
 * settings (branch banded) make qf_config 552 bytes larger: .bss 11.8K,
 * stack 3.2K. 3.5K + 0.5K fits both. */
STACK_SIZE = 3584;
HEAP_SIZE = 512;
INCLUDE sections.ld
