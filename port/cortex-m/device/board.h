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

#include "device.h"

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
/* The same, inlined in the handler (both QEMU boards): the ring of
 * device.c, a store and an index per byte, the frame's start time taken at
 * its first byte (the cost per frame counts from there). */
extern uint8_t qfd_rx_ring[QFD_RX_RING];
extern volatile uint32_t qfd_rx_head, qfd_rx_tail, qfd_rx_overflow, qfd_rx_delims;
extern volatile int qfd_frame_open;
void qfd_frame_start(void);
static inline void qfd_rx_put(uint8_t b)
{
    if (!qfd_frame_open) qfd_frame_start();
    const uint32_t h = qfd_rx_head;
    if (h - qfd_rx_tail >= QFD_RX_RING) {
        qfd_rx_overflow++; /* the stream decoder drops the frame at its delimiter */
        return;
    }
    qfd_rx_ring[h & (QFD_RX_RING - 1u)] = b;
    __asm__ volatile("" ::: "memory"); /* the byte, then the index that publishes it */
    qfd_rx_head = h + 1u;
    if (b == 0) qfd_rx_delims++;
}

/* A receive handler's loop: while HAS_BYTE (an expression: a byte is
 * waiting, its event cleared if the UART needs that) store READ_BYTE (an
 * expression reading it). The same as qfd_rx_put per byte, with the
 * indices held in registers and published once at the end (the main loop
 * does not run while the handler does). */
#define QFD_RX_DRAIN(HAS_BYTE, READ_BYTE)                                                          \
    do {                                                                                           \
        uint32_t qfd_h_ = qfd_rx_head, qfd_d_ = 0u, qfd_o_ = 0u;                                   \
        const uint32_t qfd_t_ = qfd_rx_tail;                                                       \
        int qfd_first_ = 1;                                                                        \
        while (HAS_BYTE) {                                                                         \
            const uint8_t qfd_b_ = (uint8_t)(READ_BYTE);                                           \
            if (qfd_first_) {                                                                      \
                qfd_first_ = 0;                                                                    \
                if (!qfd_frame_open) qfd_frame_start();                                            \
            }                                                                                      \
            if (qfd_h_ - qfd_t_ >= QFD_RX_RING) {                                                  \
                qfd_o_++;                                                                          \
                continue;                                                                          \
            }                                                                                      \
            qfd_rx_ring[qfd_h_++ & (QFD_RX_RING - 1u)] = qfd_b_;                                   \
            qfd_d_ += qfd_b_ == 0;                                                                 \
        }                                                                                          \
        __asm__ volatile("" ::: "memory"); /* the bytes, then the index */                         \
        qfd_rx_head = qfd_h_;                                                                      \
        if (qfd_d_) qfd_rx_delims += qfd_d_;                                                       \
        if (qfd_o_) qfd_rx_overflow += qfd_o_;                                                     \
    } while (0)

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
