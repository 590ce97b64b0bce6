/* SPDX-License-Identifier: MIT */
/*
 * Board: ARM MPS2 AN386 (Cortex-M4F) in QEMU, UART0 = CMSDK APB UART at
 * 0x40004000, receive interrupt IRQ 0, transmit interrupt IRQ 1 (QEMU's
 * mps2.c; the AN385 M3 board has the same map). The CMSDK UART holds one
 * byte each way: RX interrupt per byte, TX interrupt when the byte left.
 */
#include "board.h"

#define UART0      0x40004000u
#define UART_DATA  (*(volatile uint32_t *)(UART0 + 0x00u))
#define UART_STATE (*(volatile uint32_t *)(UART0 + 0x04u))
#define UART_CTRL  (*(volatile uint32_t *)(UART0 + 0x08u))
#define UART_INT   (*(volatile uint32_t *)(UART0 + 0x0Cu)) /* status; write 1 to clear */
#define UART_BAUD  (*(volatile uint32_t *)(UART0 + 0x10u))

#define CTRL_TX_EN    0x01u
#define CTRL_RX_EN    0x02u
#define CTRL_TX_INTEN 0x04u
#define CTRL_RX_INTEN 0x08u
#define INT_TX        0x01u
#define INT_RX        0x02u
#define STATE_TXFULL  0x01u
#define STATE_RXFULL  0x02u

#define IRQ_UART0_RX 0
#define IRQ_UART0_TX 1

const char qfd_board_name[] = "mps2-an386";

void qfd_board_init(void)
{
    UART_BAUD = 16u; /* the smallest divider (25 MHz / 16); QEMU ignores the rate */
    UART_INT = INT_TX | INT_RX;
    UART_CTRL = CTRL_TX_EN | CTRL_RX_EN | CTRL_TX_INTEN | CTRL_RX_INTEN;
    /* one priority for both: they never preempt each other */
    QFD_NVIC_IPR(IRQ_UART0_RX) = 0x40u;
    QFD_NVIC_IPR(IRQ_UART0_TX) = 0x40u;
    QFD_NVIC_ISER = (1u << IRQ_UART0_RX) | (1u << IRQ_UART0_TX);
}

/* Hand bytes to the UART while it takes them; returns how many it took.
 * Four at a time with the status test before each (the transmitter holds
 * one byte), so the loop's own test and branch come once per four. */
#define TX_ROOM() (!(UART_STATE & STATE_TXFULL))
static size_t tx_put(const uint8_t *p, size_t n)
{
    const uint8_t *q = p;
    for (const uint8_t *const end4 = p + (n & ~(size_t)3u); q != end4; q += 4) {
        if (!TX_ROOM()) return (size_t)(q - p);
        UART_DATA = q[0];
        if (!TX_ROOM()) return (size_t)(q + 1 - p);
        UART_DATA = q[1];
        if (!TX_ROOM()) return (size_t)(q + 2 - p);
        UART_DATA = q[2];
        if (!TX_ROOM()) return (size_t)(q + 3 - p);
        UART_DATA = q[3];
    }
    for (const uint8_t *const end = p + n; q != end && TX_ROOM(); q++)
        UART_DATA = *q;
    return (size_t)(q - p);
}

/* Fill while the transmitter takes bytes: on the chip one per interrupt
 * (TXFULL until it is shifted out); in QEMU the byte leaves inside the
 * write, so one pass moves a whole answer. Bounded by the queue (two runs
 * at most: the part up to the ring's end and the part from its start). */
static void tx_fill(void)
{
    const uint8_t *p;
    size_t n;
    while ((n = qfd_tx_span(&p)) != 0) {
        const size_t k = tx_put(p, n);
        qfd_tx_done(k);
        if (k != n) return;
    }
}

void qfd_board_tx_kick(void) { tx_fill(); }

/* Called with interrupts masked: WFI returns when an interrupt is pending
 * (the caller then unmasks it). */
void qfd_board_idle(void) { __asm__ volatile("wfi" ::: "memory"); }

void qfd_board_poll(void) {}

void qfd_irq0_handler(void); /* UART0 RX */
void qfd_irq1_handler(void); /* UART0 TX */

/* One byte per interrupt (the UART holds one): the event cleared before
 * the read, so a byte that comes after the read interrupts again. DATA
 * reads 0 above the byte. */
void qfd_irq0_handler(void)
{
    UART_INT = INT_RX;
    qfd_rx_put(UART_DATA);
}

void qfd_irq1_handler(void)
{
    UART_INT = INT_TX;
    tx_fill();
}
