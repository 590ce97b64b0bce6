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
/* The same, inlined in the handler (both QEMU boards): the receive state of
 * device.c in one structure (one base address in the handler). The handler
 * stores the byte and publishes it (head), and bumps `wake` when the main
 * loop has work: a delimiter (a whole frame is in the ring) or the ring
 * at least half full (so that a stream without delimiters is consumed
 * before the ring fills; frames that come one at a time never get there,
 * so the main loop sees each frame whole). `mark` = the main loop's tail +
 * QFD_RX_MARK: below it (the common case) a byte costs one compare; from
 * it on the ring is half full (wake), and at head == tail + QFD_RX_RING it
 * is full (the byte is dropped and counted; the stream decoder drops its
 * frame at the next delimiter). No call, no modulo, no time read: the
 * frame's window opens in the main loop (device.c, "cost per frame"). */
/* the longest frame on the line and its delimiter (QF_WIRE_STREAM_MAX
 * decoded, COBS adds one byte per 254), rounded up to words */
#define QFD_RX_WRAP 68u
typedef struct qfd_rx_state {
    volatile uint32_t head;     /* written by the RX interrupt */
    volatile uint32_t mark;     /* written by the main loop: its tail + QFD_RX_MARK */
    volatile uint32_t wake;     /* written by the RX interrupt */
    volatile uint32_t overflow; /* bytes dropped: the ring was full */
    volatile uint32_t idle;     /* main loop: its idle sum (device.c), here for one base register */
    uint8_t ring[QFD_RX_RING];
    /* main loop only: the ring's first bytes copied after its end when a
     * frame crosses it, so that the decoder gets the frame in one run */
    uint8_t wrap[QFD_RX_WRAP];
} qfd_rx_state;
extern qfd_rx_state qfd_rx;

/* head - tail from which a byte wakes the main loop: the free room after
 * it is at most half the ring */
#define QFD_RX_MARK (QFD_RX_RING / 2u - 1u)

/* h: head held by the caller (a register), returned advanced. b: the byte,
 * 0..255 (a UART data register read as it is: the bits above the byte read
 * as 0 on both boards). Indices only grow; their differences are taken
 * modulo 2^32 (the signed test holds while head - mark < 2^31, i.e. always:
 * head - tail never exceeds QFD_RX_RING). */
static inline uint32_t qfd_rx_store(qfd_rx_state *r, uint32_t h, uint32_t mark, uint32_t b)
{
    if ((int32_t)(h - mark) >= 0) {                  /* half full or more: the rare path */
        if (h - mark == QFD_RX_RING - QFD_RX_MARK) { /* full: head == tail + QFD_RX_RING */
            r->overflow++;
            return h;
        }
        r->ring[h & (QFD_RX_RING - 1u)] = (uint8_t)b;
        r->wake++;
        return h + 1u;
    }
    r->ring[h & (QFD_RX_RING - 1u)] = (uint8_t)b;
    if (b == 0) r->wake++;
    return h + 1u;
}

static inline void qfd_rx_put(uint32_t b)
{
    qfd_rx_state *const r = &qfd_rx;
    const uint32_t h = qfd_rx_store(r, r->head, r->mark, b);
    __asm__ volatile("" ::: "memory"); /* the byte, then the index that publishes it */
    r->head = h;
}

/* A receive handler's loop: while HAS_BYTE (an expression: a byte is
 * waiting, its event cleared if the UART needs that) store READ_BYTE (an
 * expression reading it). The same as qfd_rx_put per byte, with head held
 * in a register and published once at the end (the main loop does not run
 * while the handler does). */
#define QFD_RX_DRAIN(HAS_BYTE, READ_BYTE)                                                          \
    do {                                                                                           \
        qfd_rx_state *const qfd_r_ = &qfd_rx;                                                      \
        uint32_t qfd_h_ = qfd_r_->head;                                                            \
        const uint32_t qfd_m_ = qfd_r_->mark;                                                      \
        while (HAS_BYTE)                                                                           \
            qfd_h_ = qfd_rx_store(qfd_r_, qfd_h_, qfd_m_, (READ_BYTE));                            \
        __asm__ volatile("" ::: "memory"); /* the bytes, then the index */                         \
        qfd_r_->head = qfd_h_;                                                                     \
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
