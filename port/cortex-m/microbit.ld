/* QEMU microbit: nRF51822 (Cortex-M0; the firmware is built for the M0+,
 * which has the same ARMv6-M instruction set): 256K flash, 16K RAM. */
MEMORY
{
    FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 256K
    RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 16K
}
STACK_SIZE = 4K;
INCLUDE sections.ld
