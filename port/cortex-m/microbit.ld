/* QEMU microbit: nRF51822 (Cortex-M0; the firmware is built for the M0+,
 * which has the same ARMv6-M instruction set): 256K flash, 16K RAM. */
MEMORY
{
    FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 256K
    RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 16K
}
/* 16K of RAM: .data + .bss (the profiled chain, ~11K), the heap, the stack.
 * Measured by the firmware over a whole run (its "memory" line, checked
 * there): stack 2.0K deepest (set-up: the settings text parse and a whole
 * qf_config on main's stack; a step alone stays under 1K), heap 0.4K (stdout
 * is unbuffered). 3K + 0.5K leaves room for the settings struct to grow. */
STACK_SIZE = 3K;
HEAP_SIZE = 512;
INCLUDE sections.ld
