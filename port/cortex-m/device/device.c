/* SPDX-License-Identifier: MIT */
/*
 * The device loop: qfilter inside a tracker's device firmware.
 *
 *   UART RX interrupt -> rx ring -> main loop: COBS stream decoder
 *   (port/wire, the bridge's code) -> pose frame: the chain of its device id
 *   -> filtered frame encoded (CRC-32C, COBS) -> tx ring -> UART TX
 *   interrupt; control frame (port/wire/ctl.h): configure / reset /
 *   statistics, answered by an acknowledgement on the same tx ring.
 *
 * Never blocks on output: an answer that does not fit the tx ring whole is
 * dropped and counted (QF_CTL_STAT_OUT_DROPS). Never allocates: every buffer
 * is static and sized at compile time (device.h). A byte that arrives while
 * the rx ring is full is dropped and counted (QF_CTL_STAT_RX_OVERFLOW); the
 * stream decoder then drops the frame it belonged to at the next delimiter.
 *
 * QFD_FX: the fixed-point chain (qf_fx_chain, for cores without an FPU) in
 * place of the float chain; the wire stays float32, converted on the device.
 */
#include <stdio.h>
#include <string.h>

#include "board.h"
#include "counter.h"
#include "ctl.h"
#include "device.h"
#include "qfilter/qfilter.h"
#include "wire.h"

#ifdef QFD_FX
#include "qfilter/fx_chain.h"
typedef qf_fx_chain qfd_chain;
#define qfd_chain_init  qf_fx_chain_init
#define qfd_chain_reset qf_fx_chain_reset
#define qfd_chain_step  qf_fx_chain_step_float
#define QFD_CHAIN_KIND  "fixed"
#else
typedef qf_chain qfd_chain;
#define qfd_chain_init  qf_chain_init
#define qfd_chain_reset qf_chain_reset
#define qfd_chain_step  qf_chain_step
#define QFD_CHAIN_KIND  "float"
#endif

/* ---- rings (single producer, single consumer; indices only grow) -------
 * The indices are volatile, the bytes are not: each side orders its byte
 * accesses before (producer) or after (consumer) its index access with a
 * compiler barrier, which on a single Cortex-M core is all that is needed,
 * and the consumer can then hand a contiguous run to the decoder (or the
 * UART) as it is, with no copy. */
#define QFD_BARRIER() __asm__ volatile("" ::: "memory")
/* the receive side is shared with board.h's qfd_rx_put / QFD_RX_DRAIN
 * (inlined in the board's RX interrupt) */
qfd_rx_state qfd_rx = {0u, QFD_RX_MARK, 0u, 0u, 0u, {0}, {0}};
static uint32_t rx_tail; /* main loop only; qfd_rx.mark = rx_tail + QFD_RX_MARK */

static uint8_t tx_ring[QFD_TX_RING];
static volatile uint32_t tx_head; /* written by the main loop */
static volatile uint32_t tx_tail; /* written by the TX interrupt */
static volatile int tx_busy;      /* the TX interrupt chain is running */

/* ---- cost per frame (README.md "Cost per frame") -------------------------
 * Instructions from the receive interrupt of a frame's first byte to the
 * last byte of its answer handed to the UART, idle time (WFI, or a polling
 * board's empty passes, both with interrupts masked) taken out. The window
 * opens at the wake-up from idle on which the first byte's interrupt runs
 * (the time read just before it), or, when bytes came while the main loop
 * was busy, when the main loop sees them. Exact when frames do not overlap
 * (the host waits for each answer: qf-devctl's profile runs); with frames
 * overlapping, every instruction still falls into one window (the next
 * frame's interrupts into this one's, its window opening at this one's
 * end), so a frame's figure is an upper bound and the mean stays right. */
static qfp_counter counter;
#define idle_ticks qfd_rx.idle  /* main loop only (read by frame_done in the TX interrupt) */
static volatile int frame_open; /* a frame's first byte came, its answer not yet out */
/* 64 bits: the time base passes 2^32 ticks after ~4.5 min (virtual time, idle included) */
static volatile uint64_t frame_t0;
static volatile uint32_t frame_idle0;
static uint32_t frame_step_ticks;    /* the chain step of the frame being answered */
static volatile int tx_pose_pending; /* the last bytes queued end a pose answer */
typedef struct qfd_cost {
    uint32_t count, min, max, io_min, io_max, step_min, step_max;
    uint64_t sum, io_sum, step_sum;
} qfd_cost;
static qfd_cost cost;
static uint32_t worst_units;

/* The time base: SysTick (24 bits, the processor clock; under QEMU -icount
 * a fixed number of ticks per instruction) extended to 64 bits by counting
 * its wraps in the SysTick interrupt, which has the highest priority so
 * that the count is current in the UART handlers; inside a masked section a
 * wrap not yet counted is recognised by the pending bit. On a board whose
 * DWT cycle counter runs (counter.c picks it), its 32 bits are used as they
 * are (67 s at 64 MHz: longer than any frame). */
#define SYST_CSR   (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR   (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR   (*(volatile uint32_t *)0xE000E018u)
#define SCB_ICSR   (*(volatile uint32_t *)0xE000ED04u)
#define SCB_SHPR3  (*(volatile uint32_t *)0xE000ED20u)
#define DWT_CYCCNT (*(volatile uint32_t *)0xE0001004u)
static volatile uint32_t systick_wraps;
/* SysTick's reload: the 24-bit maximum (one wrap every 0.67 s on MPS2,
 * 1.05 s on the micro:bit), also the mask of the idle differences. */
#define QFD_SYSTICK_RELOAD 0xFFFFFFu

void qfd_systick_handler(void);
void qfd_systick_handler(void) { systick_wraps++; }

static inline uint64_t now64(void)
{
    if (counter.kind == QFP_COUNTER_DWT) return DWT_CYCCNT;
    /* the pending bit read before and after the counter: equal, it says
     * whether the value read is past a wrap the interrupt has not counted
     * yet (masked sections); different, the wrap came in between: again */
    uint32_t w, v, p0, p1;
    do {
        w = systick_wraps;
        p0 = SCB_ICSR & (1u << 26); /* PENDSTSET */
        v = QFD_SYSTICK_RELOAD - SYST_CVR;
        p1 = SCB_ICSR & (1u << 26);
    } while (w != systick_wraps || p0 != p1);
    if (p0) w++; /* wrapped, interrupt not yet taken */
    return (uint64_t)w * (QFD_SYSTICK_RELOAD + 1u) + v;
}

/* The counter register the idle loop reads (one load a side): the idle
 * periods, which the masked WFI (or a polling board's wait for a pending
 * interrupt) ends at the latest at the next SysTick wrap, so a difference
 * modulo the counter width is exact. */
static volatile const uint32_t *tick_reg;

static void timebase_init(void)
{
    tick_reg = counter.kind == QFP_COUNTER_DWT ? &DWT_CYCCNT : &SYST_CVR;
    if (counter.kind == QFP_COUNTER_DWT) return;
    SCB_SHPR3 &= 0x00FFFFFFu; /* SysTick priority 0: above the UART's */
    SYST_CSR = 0u;
    SYST_RVR = QFD_SYSTICK_RELOAD; /* calibrated at 0xFFFFFF: the tick rate is the same */
    SYST_CVR = 0u;
    SYST_CSR = 0x7u; /* processor clock, TICKINT (count the wraps), enable */
}

static uint32_t ticks_to_units(uint64_t ticks)
{
    const uint32_t tp = counter.ticks_per_1000;
    const uint64_t u = tp ? (ticks * 1000u + tp / 2u) / tp : ticks;
    return u > 0xFFFFFFFFu ? 0xFFFFFFFFu : (uint32_t)u;
}

static void cost_clear(void)
{
    memset(&cost, 0, sizeof cost);
    cost.min = cost.io_min = cost.step_min = 0xFFFFFFFFu;
}

/* interrupt context (the TX interrupt, or the main loop for a polling board) */
#ifndef QFD_BOARD_IDLE_WFI
/* A polling board's idle moves the transmitter (qfd_board_poll), so an
 * answer can end inside an idle period: frame_done then takes out the part
 * of that period already passed (idle_wait's start of it). */
static volatile uint32_t idle_t0;
static volatile int idle_in;
#endif

__attribute__((noinline)) static void frame_done(void)
{
    const uint64_t end = now64();
    const uint64_t elapsed = end - frame_t0;
    uint32_t idle32 = idle_ticks - frame_idle0;
#ifndef QFD_BOARD_IDLE_WFI
    if (idle_in)
        idle32 += counter.kind == QFP_COUNTER_DWT ? *tick_reg - idle_t0
                                                  : (idle_t0 - *tick_reg) & QFD_SYSTICK_RELOAD;
#endif
    const uint64_t idle = idle32;
    frame_open = 0;
    if (idle > elapsed) return; /* cannot happen with a monotonic time base */
    const uint32_t units = ticks_to_units(elapsed - idle);
    const uint32_t step = ticks_to_units(frame_step_ticks);
    const uint32_t io = units > step ? units - step : 0u;
    if (units > worst_units) worst_units = units;
    cost.count++;
    cost.sum += units;
    cost.io_sum += io;
    cost.step_sum += step;
    if (units < cost.min) cost.min = units;
    if (units > cost.max) cost.max = units;
    if (io < cost.io_min) cost.io_min = io;
    if (io > cost.io_max) cost.io_max = io;
    if (step < cost.step_min) cost.step_min = step;
    if (step > cost.step_max) cost.step_max = step;
}

/* main loop: a frame's window opens (t0 read at the wake-up before its
 * first byte's interrupt, or now) */
static void frame_start(uint64_t t0)
{
    frame_t0 = t0;
    frame_idle0 = idle_ticks;
    frame_open = 1;
}

void qfd_rx_byte(uint8_t b) { qfd_rx_put(b); }

/* The queue drained up to its head (tx_tail == tx_head): the last byte
 * handed over ends an answer (every answer ends with its delimiter, and
 * answers are queued whole). */
static void tx_drained(void)
{
    if (frame_open) {
        if (tx_pose_pending)
            frame_done();
        else
            frame_open = 0; /* an acknowledgement: not a frame's cost */
    }
}

int qfd_tx_next(uint8_t *b)
{
    const uint32_t t = tx_tail;
    const uint32_t h = tx_head;
    if (t == h) {
        tx_busy = 0;
        return 0;
    }
    QFD_BARRIER();
    *b = tx_ring[t & (QFD_TX_RING - 1u)];
    tx_tail = t + 1u;
    if (t + 1u == h) tx_drained();
    return 1;
}

size_t qfd_tx_span(const uint8_t **p)
{
    const uint32_t t = tx_tail;
    const uint32_t h = tx_head;
    if (t == h) {
        tx_busy = 0;
        return 0;
    }
    QFD_BARRIER();
    const uint32_t at = t & (QFD_TX_RING - 1u);
    const uint32_t n = h - t;
    *p = tx_ring + at;
    return n < QFD_TX_RING - at ? n : QFD_TX_RING - at;
}

void qfd_tx_done(size_t n)
{
    if (n == 0) return;
    const uint32_t t = tx_tail + (uint32_t)n;
    tx_tail = t;
    if (t == tx_head) tx_drained();
}

/* ---- state -------------------------------------------------------------- */
static qfd_chain chains[QFD_MAX_DEVICES];
#ifdef QFD_NO_SCRATCH
/* No room for a second chain (the micro:bit's 16 KiB): a CONFIGURE whose
 * text parses is initialised in place, and if the chain's init refuses it
 * the device's previous settings are initialised again (a restart). */
static qf_config current[QFD_MAX_DEVICES];
#else
static qfd_chain scratch; /* a CONFIGURE is built here first: a failure leaves the chain */
#endif
static qf_wire_stream stream;
static qfd_stats stats;
static const char *const default_settings[] = QFD_DEFAULT_SETTINGS;

static uint8_t last_run[QFD_MAX_DEVICES]; /* run id of each device's tracker, 0: none yet */

/* CONFIGURE text being assembled (one at a time per link) */
static char text[QF_CTL_TEXT_MAX + 1u];
static size_t text_len;
static int text_device = -1;
static uint16_t text_token;

/* Publish n bytes written at tx_head and start the transmitter if idle. */
static void tx_publish(uint32_t h, size_t n, int pose)
{
    QFD_BARRIER(); /* the bytes, then the index that publishes them */
    const uint32_t m = qfd_irq_save();
    tx_pose_pending = pose;
    tx_head = h + (uint32_t)n;
    if (!tx_busy) {
        tx_busy = 1;
        qfd_board_tx_kick();
    }
    qfd_irq_restore(m);
}

/* Queue n bytes whole, or drop them all. Returns 1 if queued. */
static int tx_queue(const uint8_t *p, size_t n, int pose)
{
    const uint32_t h = tx_head;
    if (QFD_TX_RING - (h - tx_tail) < n) {
        stats.v[QF_CTL_STAT_OUT_DROPS]++;
        return 0;
    }
    const uint32_t at = h & (QFD_TX_RING - 1u);
    const size_t first = n < QFD_TX_RING - at ? n : QFD_TX_RING - at;
    memcpy(tx_ring + at, p, first);
    memcpy(tx_ring, p + first, n - first);
    tx_publish(h, n, pose);
    return 1;
}

static qf_status configure(unsigned d, const char *settings)
{
    qf_config cfg;
    qf_config_defaults(&cfg, QF_FILTER_NONE);
    qf_status st = qf_config_parse(&cfg, settings, NULL);
    if (st != QF_OK) return st; /* the chain was not touched */
#ifdef QFD_NO_SCRATCH
    st = qfd_chain_init(&chains[d], &cfg);
    if (st != QF_OK) {
        (void)qfd_chain_init(&chains[d], &current[d]);
        return st;
    }
    current[d] = cfg;
#else
    st = qfd_chain_init(&scratch, &cfg);
    if (st != QF_OK) return st;
    chains[d] = scratch;
#endif
    return QF_OK;
}

static void handle_pose(const qf_wire_pose *in)
{
    stats.v[QF_CTL_STAT_FRAMES_IN]++;
    if (in->device >= QFD_MAX_DEVICES) return; /* no chain for it: not answered */
    /* the tracker restarted (a new run id, wire.h): its time and sequence
     * start over, so the chain does too, as in the bridge */
    const uint8_t run = qf_wire_run_id(in);
    if (run != QF_WIRE_RUN_NONE) {
        if (last_run[in->device] != QF_WIRE_RUN_NONE && run != last_run[in->device])
            qfd_chain_reset(&chains[in->device]);
        last_run[in->device] = run;
    }
    qf_sample s;
    qf_wire_to_sample(in, &s);
    qf_pose out;
    /* the step alone, from the counter register (a step is far shorter
     * than a SysTick period) */
    volatile const uint32_t *const reg = tick_reg;
    const uint32_t t0 = *reg;
    const qf_status st = qfd_chain_step(&chains[in->device], &s, &out);
    const uint32_t t1 = *reg;
    frame_step_ticks = counter.kind == QFP_COUNTER_DWT ? t1 - t0 : (t0 - t1) & QFD_SYSTICK_RELOAD;
    if (qf_status_is_error(st)) return;
    if (qf_status_is_reject(st)) stats.v[QF_CTL_STAT_REJECTED]++;
    qf_wire_pose w;
    qf_wire_from_output(&w, in->device, in->seq, in->t_ns, &out, st,
                        (in->flags & QF_WIRE_F_POSITION) != 0);
    /* encoded straight into the tx ring when it has the room in one run (a
     * pose on the line is always QF_WIRE_SERIAL_MAX bytes), else through a
     * buffer and split at the ring's end */
    const uint32_t h = tx_head;
    const uint32_t at = h & (QFD_TX_RING - 1u);
    if (QFD_TX_RING - (h - tx_tail) >= QF_WIRE_SERIAL_MAX &&
        QFD_TX_RING - at >= QF_WIRE_SERIAL_MAX) {
        const size_t n = qf_wire_encode_serial(&w, tx_ring + at, QF_WIRE_SERIAL_MAX);
        if (n) {
            tx_publish(h, n, 1);
            stats.v[QF_CTL_STAT_FRAMES_OUT]++;
        }
        return;
    }
    uint8_t frame[QF_WIRE_SERIAL_MAX];
    const size_t n = qf_wire_encode_serial(&w, frame, sizeof frame);
    if (n && tx_queue(frame, n, 1)) stats.v[QF_CTL_STAT_FRAMES_OUT]++;
}

static void snapshot_stats(void)
{
    const qf_wire_stream_stats *w = &stream.stats;
    stats.v[QF_CTL_STAT_CRC] = (uint32_t)w->crc_errors;
    stats.v[QF_CTL_STAT_COBS] = (uint32_t)w->cobs_errors;
    stats.v[QF_CTL_STAT_LENGTH] = (uint32_t)w->length_errors;
    stats.v[QF_CTL_STAT_FORMAT] = (uint32_t)w->format_errors;
    stats.v[QF_CTL_STAT_OVERSIZE] = (uint32_t)w->oversize;
    stats.v[QF_CTL_STAT_RESYNCS] = (uint32_t)w->resyncs;
    stats.v[QF_CTL_STAT_CONTROL] = (uint32_t)w->controls;
    stats.v[QF_CTL_STAT_RX_OVERFLOW] = qfd_rx.overflow;
    stats.v[QF_CTL_STAT_WORST_UNITS] = worst_units;
}

/* PROFILE acknowledgement payload (QF_CTL_PROF_*), then the figures restart */
static void profile_payload(qf_ctl_frame *ack)
{
    const uint32_t m = qfd_irq_save();
    const qfd_cost c = cost;
    cost_clear();
    qfd_irq_restore(m);
    const uint32_t n = c.count ? c.count : 1u;
    const uint32_t v[QF_CTL_PROF_COUNT] = {c.count,
                                           c.count ? c.min : 0u,
                                           c.max,
                                           (uint32_t)(c.sum * 10u / n),
                                           c.count ? c.io_min : 0u,
                                           c.io_max,
                                           (uint32_t)(c.io_sum * 10u / n),
                                           c.count ? c.step_min : 0u,
                                           c.step_max,
                                           (uint32_t)(c.step_sum * 10u / n)};
    ack->len = (uint8_t)(QF_CTL_PROF_COUNT * 4u);
    for (unsigned k = 0; k < QF_CTL_PROF_COUNT; k++)
        qf_ctl_put_u32(ack->payload + 4u * k, v[k]);
}

static uint8_t control_configure(const qf_ctl_frame *c)
{
    if (c->flags_status & ~QF_CTL_F_KNOWN) return QF_CTL_ST_OP;
    if (c->offset == 0) {
        text_len = 0;
        text_device = c->device;
        text_token = c->token;
    } else if (text_device != c->device || text_token != c->token || c->offset != text_len) {
        text_device = -1;
        return QF_CTL_ST_SEQUENCE;
    }
    if (text_len + c->len > QF_CTL_TEXT_MAX) {
        text_device = -1;
        return QF_CTL_ST_SEQUENCE;
    }
    memcpy(text + text_len, c->payload, c->len);
    text_len += c->len;
    if (!(c->flags_status & QF_CTL_F_LAST)) return QF_CTL_ST_MORE;
    text[text_len] = '\0';
    text_device = -1;
    if (strlen(text) != text_len) return (uint8_t)QF_ERR_PARAM; /* a NUL inside */
    return (uint8_t)configure(c->device, text);
}

/* The deepest stack use since start: main paints the free stack, the log
 * line of a STATS request reports the lowest word written since. */
#define STACK_PAINT 0x5AC4C0DEu
extern uint32_t __stack_limit__[], __stack_top__[];

static uint32_t stack_peak(void)
{
    const uint32_t *w = __stack_limit__;
    while (w < __stack_top__ && *w == STACK_PAINT)
        w++;
    return (uint32_t)((const char *)__stack_top__ - (const char *)w);
}

__attribute__((noinline)) static void handle_control(const qf_ctl_frame *c)
{
    qf_ctl_frame ack;
    memset(&ack, 0, sizeof ack);
    ack.device = c->device;
    ack.op = (uint8_t)(c->op | QF_CTL_ACK);
    ack.token = c->token;
    ack.offset = c->offset;
    if (c->op & QF_CTL_ACK) return; /* an acknowledgement echoed back: not ours to answer */
    if (c->device >= QFD_MAX_DEVICES) {
        ack.flags_status = QF_CTL_ST_DEVICE;
    } else if (c->op == QF_CTL_OP_CONFIGURE) {
        ack.flags_status = control_configure(c);
    } else if (c->op == QF_CTL_OP_RESET && c->len == 0 && c->flags_status == 0) {
        qfd_chain_reset(&chains[c->device]);
        ack.flags_status = (uint8_t)QF_OK;
    } else if (c->op == QF_CTL_OP_STATS && c->len == 0 && c->flags_status == 0) {
        snapshot_stats();
        ack.len = (uint8_t)(QF_CTL_STATS_COUNT * 4u);
        for (unsigned k = 0; k < QF_CTL_STATS_COUNT; k++)
            qf_ctl_put_u32(ack.payload + 4u * k, stats.v[k]);
        ack.flags_status = (uint8_t)QF_OK;
    } else if (c->op == QF_CTL_OP_PROFILE && c->len == 0 && c->flags_status == 0) {
        profile_payload(&ack);
        ack.flags_status = (uint8_t)QF_OK;
    } else {
        ack.flags_status = QF_CTL_ST_OP;
    }
    uint8_t frame[QF_WIRE_STREAM_MAX + QF_COBS_MAX_OVERHEAD(QF_WIRE_STREAM_MAX) + 1u];
    const size_t n = qf_ctl_encode_serial(&ack, frame, sizeof frame);
    if (n) tx_queue(frame, n, 0);
    if (c->op == QF_CTL_OP_STATS && ack.flags_status == QF_OK) { /* the log, after the answer */
        printf("qf-device stats");
        for (unsigned k = 0; k < QF_CTL_STATS_COUNT; k++)
            printf(" %lu", (unsigned long)stats.v[k]);
        printf(" stack_peak %lu stack_size %lu\n", (unsigned long)stack_peak(),
               (unsigned long)((const char *)__stack_top__ - (const char *)__stack_limit__));
    }
}

/* ---- idle (interrupts masked) -------------------------------------------- */
#ifdef QFD_BOARD_IDLE_WFI
#define BOARD_IDLE()   __asm__ volatile("wfi" ::: "memory") /* the board's idle is WFI: inlined */
#define IDLE_ENTER(t0) ((void)0)
#define IDLE_LEAVE()   ((void)0)
#else
#define BOARD_IDLE()   qfd_board_idle()
#define IDLE_ENTER(t0) (idle_t0 = (t0), idle_in = 1)
#define IDLE_LEAVE()   (idle_in = 0)
#endif
/* let the pending handler run, then mask again */
#define IRQ_WINDOW() __asm__ volatile("cpsie i\n\tcpsid i" ::: "memory")

/* Nothing received and no frame open: wait for a byte. The frame's window
 * opens at the time read on the wake-up before its interrupt runs. */
static void wait_first_byte(void)
{
    uint64_t t1;
    do {
        const uint32_t t0 = *tick_reg;
        BOARD_IDLE();
        const uint32_t t = *tick_reg;
        t1 = now64();
        idle_ticks += counter.kind == QFP_COUNTER_DWT ? t - t0 : (t0 - t) & QFD_SYSTICK_RELOAD;
        IRQ_WINDOW();
    } while (qfd_rx.head == rx_tail);
    frame_start(t1);
}

/* Wait until the RX interrupt has work for the main loop (qfd_rx.wake moved
 * from seen): the pass per received byte, so kept to two counter loads
 * around WFI, the idle sum and the unmask/mask. */
static void idle_wait(uint32_t seen)
{
    volatile const uint32_t *const reg = tick_reg;
    uint32_t idle = idle_ticks;
    if (counter.kind == QFP_COUNTER_DWT) { /* counts up, 32 bits */
        do {
            const uint32_t t0 = *reg;
            IDLE_ENTER(t0);
            BOARD_IDLE();
            IDLE_LEAVE();
            idle += *reg - t0;
            idle_ticks = idle;
            IRQ_WINDOW();
        } while (qfd_rx.wake == seen);
    } else { /* SysTick: counts down, 24 bits */
        do {
            const uint32_t t0 = *reg;
            IDLE_ENTER(t0);
            BOARD_IDLE();
            IDLE_LEAVE();
            idle += (t0 - *reg) & QFD_SYSTICK_RELOAD;
            idle_ticks = idle;
            IRQ_WINDOW();
        } while (qfd_rx.wake == seen);
    }
}

/* The received bytes cross the ring's end, n of them before it: the first
 * ones after it (more of them received) copied behind the end
 * (qfd_rx.wrap), as many as a frame of up to QFD_RX_WRAP bytes starting n
 * before the end needs, so that the decoder gets such a frame in one run
 * (its whole-frame pass) rather than in two (its byte loop). Returns the
 * bytes copied. */
static size_t wrap_copy(size_t n, size_t more)
{
    size_t k = QFD_RX_WRAP - n;
    if (k > more) k = more;
    size_t i = 0;
    for (; i + 4u <= k; i += 4u) { /* both word-aligned: after five words (board.h) */
        uint32_t w;
        memcpy(&w, __builtin_assume_aligned(qfd_rx.ring + i, 4), sizeof w);
        memcpy(__builtin_assume_aligned(qfd_rx.wrap + i, 4), &w, sizeof w);
    }
    for (; i < k; i++)
        qfd_rx.wrap[i] = qfd_rx.ring[i];
    return k;
}

int main(void)
{
    {
        uint32_t *sp;
        __asm__ volatile("mov %0, sp" : "=r"(sp));
        for (volatile uint32_t *w = __stack_limit__; w < sp - 16; w++)
            *w = STACK_PAINT;
    }
    setvbuf(stdout, NULL, _IONBF, 0);
    qfp_counter_init(&counter);
    timebase_init();
    cost_clear();
    qf_wire_stream_init(&stream);
    for (unsigned d = 0; d < QFD_MAX_DEVICES; d++) {
        const char *s =
            d < sizeof default_settings / sizeof default_settings[0] ? default_settings[d] : "none";
        qf_status st = configure(d, s);
        if (st != QF_OK) st = configure(d, "none");
        printf("qf-device device %u %s %s\n", d, st == QF_OK ? "settings" : "error", s);
    }
    printf("qf-device board %s chain %s devices %u chain_bytes %u rx_ring %u tx_ring %u "
           "ticks_per_1000 %lu ready\n",
           qfd_board_name, QFD_CHAIN_KIND, (unsigned)QFD_MAX_DEVICES, (unsigned)sizeof(qfd_chain),
           (unsigned)QFD_RX_RING, (unsigned)QFD_TX_RING, (unsigned long)counter.ticks_per_1000);
    qfd_board_init();
    uint32_t wake_seen = 0;
    for (;;) {
        /* Nothing to do (no whole frame received, the ring under half
         * full: qfd_rx.wake unchanged): idle, with interrupts masked so
         * that no handler runs inside the idle time (an interrupt still
         * wakes WFI; it runs between the unmask and the mask, outside the
         * idle time). Woken per frame, not per byte: the pass per received
         * byte is the few instructions of idle_wait. */
        const uint32_t m = qfd_irq_save();
        if (qfd_rx.wake == wake_seen) {
            if (!frame_open && qfd_rx.head == rx_tail) wait_first_byte();
            idle_wait(wake_seen);
        }
        qfd_irq_restore(m);
        qfd_board_poll();
        /* Every wake counted so far (read before head) is for bytes before
         * h: all of them are consumed below. */
        wake_seen = qfd_rx.wake;
        const uint32_t h = qfd_rx.head;
        uint32_t t = rx_tail;
        QFD_BARRIER(); /* the index, then the bytes it publishes */
        while (t != h) {
            const uint32_t at = t & (QFD_RX_RING - 1u);
            const uint32_t left = h - t;
            size_t n = left < QFD_RX_RING - at ? left : QFD_RX_RING - at;
            if (n < left && n < QFD_RX_WRAP) n += wrap_copy(n, left - n);
            size_t used = 0;
            qf_wire_pose pose;
            qf_ctl_frame ctl;
            const qf_wire_kind k =
                qf_wire_stream_feed_any(&stream, qfd_rx.ring + at, n, &used, &pose, &ctl);
            t += (uint32_t)used;
            QFD_BARRIER(); /* the bytes read, then the index that frees them */
            rx_tail = t;
            qfd_rx.mark = t + QFD_RX_MARK;
            if (k == QF_WIRE_POSE)
                handle_pose(&pose);
            else if (k == QF_WIRE_CONTROL)
                handle_control(&ctl);
        }
        /* bytes of the next frame came while this pass ran: its window
         * opens now */
        if (!frame_open && qfd_rx.head != rx_tail) frame_start(now64());
    }
}
