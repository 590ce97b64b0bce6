/* SPDX-License-Identifier: MIT */
/*
 * Board: BBC micro:bit (nRF51822, Cortex-M0) in QEMU, UART0 at 0x40002000,
 * IRQ 2. Receive by interrupt (RXDRDY event, QEMU's model has a 6-byte
 * FIFO); transmit polled from the main loop (qfd_board_poll): QEMU 7.2's
 * model raises TXDRDY without updating its interrupt line when a byte
 * leaves late (the chardev was busy), so an interrupt-driven transmitter
 * could wait for an event that never interrupts. Polling the event costs
 * a load per main-loop pass and works on the real chip as well. Idle is
 * that poll until an interrupt is pending (no WFI: it would stop the
 * transmitter between bytes on the chip).
 */
#include "board.h"

#define UART0         0x40002000u
#define REG(off)      (*(volatile uint32_t *)(UART0 + (off)))
#define UART_STARTRX  REG(0x000u)
#define UART_STARTTX  REG(0x008u)
#define EVENTS_RXDRDY REG(0x108u)
#define EVENTS_TXDRDY REG(0x11Cu)
#define UART_INTENSET REG(0x304u)
#define UART_ENABLE   REG(0x500u)
#define UART_PSELTXD  REG(0x50Cu)
#define UART_PSELRXD  REG(0x514u)
#define UART_RXD      REG(0x518u)
#define UART_TXD      REG(0x51Cu)
#define UART_BAUDRATE REG(0x524u)
#define INTEN_RXDRDY  (1u << 2)
#define IRQ_UART0     2

const char qfd_board_name[] = "microbit";

static int tx_in_flight; /* a byte was written to TXD: each next one waits for its TXDRDY */

void qfd_board_init(void)
{
    UART_PSELTXD = 24u; /* the micro:bit's USB-serial pins */
    UART_PSELRXD = 25u;
    UART_BAUDRATE = 0x01D7E000u; /* 115200 (QEMU ignores the rate) */
    UART_ENABLE = 4u;
    EVENTS_RXDRDY = 0u;
    EVENTS_TXDRDY = 0u;
    UART_INTENSET = INTEN_RXDRDY;
    UART_STARTRX = 1u;
    UART_STARTTX = 1u;
    QFD_NVIC_IPR(IRQ_UART0) = 0x40u;
    QFD_NVIC_ISER = 1u << IRQ_UART0;
}

/* Move bytes while the transmitter takes them: on the chip that is one a
 * byte time (the loop ends at the first TXDRDY not yet there); in QEMU the
 * byte leaves at once, so a pass empties the queue. Bounded by the queue. */
void qfd_board_poll(void)
{
    const uint8_t *p;
    size_t n;
    while ((n = qfd_tx_span(&p)) != 0) { /* two runs at most (the ring wraps once) */
        size_t k = 0;
        if (!tx_in_flight) { /* the transmitter idle since start: no event to wait for */
            UART_TXD = p[0];
            tx_in_flight = 1;
            k = 1;
        }
        while (k < n && EVENTS_TXDRDY) { /* the previous byte left */
            EVENTS_TXDRDY = 0u;
            UART_TXD = p[k++];
        }
        qfd_tx_done(k);
        if (k < n) return;
    }
}

void qfd_board_tx_kick(void) { qfd_board_poll(); }

/* Called with interrupts masked: poll the transmitter until an interrupt is
 * pending (the UART's, or SysTick's: the time base counts its wraps), as WFI
 * would wait for one, then return so that the caller unmasks it. */
#define NVIC_ISPR (*(volatile uint32_t *)0xE000E200u)
#define SCB_ICSR  (*(volatile uint32_t *)0xE000ED04u)
void qfd_board_idle(void)
{
    do
        qfd_board_poll();
    while (!(NVIC_ISPR & (1u << IRQ_UART0)) && !(SCB_ICSR & (1u << 26)));
}

void qfd_irq2_handler(void); /* UART0 */

void qfd_irq2_handler(void)
{
    /* the event cleared before the read: QEMU sets it again while bytes
     * remain; RXD reads 0 above the byte */
    QFD_RX_DRAIN(EVENTS_RXDRDY ? (EVENTS_RXDRDY = 0u, 1) : 0, UART_RXD);
}
