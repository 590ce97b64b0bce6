/* SPDX-License-Identifier: MIT */
/*
 * The board layer of the device firmware: what a board provides to the
 * device loop (device.c). Port to a new board by implementing these for its
 * UART and its interrupt controller (README.md, "Port checklist"); the loop
 * itself, the wire codec and the library need no change.
 *
 * Interrupt contract: the board's UART receive interrupt calls
 * qfd_rx_byte() once per received byte; its transmit interrupt (or a poll
 * from qfd_board_tx_kick) calls qfd_tx_next() to get the next byte and stops
 * the transmitter when that returns 0. Both run at one interrupt priority
 * (they never nest with each other); the main loop protects its side of the
 * rings with qfd_irq_save/restore.
 */
#ifndef QFD_BOARD_H
#define QFD_BOARD_H

#include <stddef.h>
#include <stdint.h>

/* Name printed at start-up ("mps2-an386", "microbit"). */
extern const char qfd_board_name[];

/* UART: 8N1, receive interrupt on, transmit idle. */
void qfd_board_init(void);
/* Start transmitting: called by the main loop (interrupts masked) after it
 * queued bytes while the transmitter was idle. The board takes the first
 * byte with qfd_tx_next() and lets its transmit interrupt take the rest. */
void qfd_board_tx_kick(void);
/* Wait for an interrupt (WFI, or nothing on a board that polls). */
void qfd_board_idle(void);
/* Called once per main-loop pass: a board that polls its transmitter moves
 * the next byte here (a board with a transmit interrupt does nothing). */
void qfd_board_poll(void);

/* Device loop hooks called from the board's interrupt handlers. */
void qfd_rx_byte(uint8_t b);
/* The next byte to send: 1 with *b, or 0 when the queue is empty (the board
 * then leaves the transmitter idle until the next kick). */
int qfd_tx_next(uint8_t *b);
/* The same a run at a time (what both QEMU boards use): qfd_tx_span() gives
 * the bytes queued contiguously from the next one (*p, the count; 0 when the
 * queue is empty, as qfd_tx_next), the board hands the first k of them to
 * its UART and then calls qfd_tx_done(k). Saves a call per byte. */
size_t qfd_tx_span(const uint8_t **p);
void qfd_tx_done(size_t k);

/* Critical section: mask interrupts, return the previous mask. Cortex-M
 * PRIMASK, the same on every core; a board with an RTOS may replace it. */
static inline uint32_t qfd_irq_save(void)
{
    uint32_t primask;
    __asm__ volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask)::"memory");
    return primask;
}
static inline void qfd_irq_restore(uint32_t primask)
{
    __asm__ volatile("msr primask, %0" ::"r"(primask) : "memory");
}

/* NVIC (ARMv6-M and ARMv7-M alike) */
#define QFD_NVIC_ISER   (*(volatile uint32_t *)0xE000E100u)
#define QFD_NVIC_IPR(n) (*(volatile uint8_t *)(0xE000E400u + (n)))

#endif
