/* SPDX-License-Identifier: MIT */
/* QEMU mps2-an500: Cortex-M7 (AN500). ZBT SSRAM1 at 0x0 holds the image (QEMU -kernel
 * loads it there), ZBT SSRAM2/3 at 0x20000000 is the data RAM. */
MEMORY
{
    FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 4M
    RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 4M
}
STACK_SIZE = 16K;
HEAP_SIZE = 4K;
INCLUDE sections.ld
