/* The RCX's host link: protocol frames inside LNP integrity packets.
 * brickOS calls the handler from its IR interrupt, so it only queues the
 * decoded frame; the main loop hands queued frames to the protocol.
 *
 * Sending: lnp_integrity_write returns only when the whole packet is on
 * the air (brickOS waits for a quiet line first, then for the echo of
 * every byte): 69 ms for a 15-byte Telemetry at 2400 baud, 325 ms for a
 * 64-byte ISO-TP frame, more than a 100 ms control period. Called from the
 * main loop it would hold the control step up, so a brickOS task of its
 * own (execi) does the writing, while main goes on stepping. Main hands it
 * one packet at a time: link_rcx_ready() is true while the sender is idle,
 * and only then does main take the next frame from the protocol (so
 * brick_tx picks what goes first, replies before telemetry, at the moment
 * the line can take it) and encode it into tx_buf. tx_buf is the only
 * thing the two tasks share, and it has one owner at a time: main while
 * tx_len is 0, the sender from the moment main sets tx_len (one byte
 * write, atomic on the H8/300; the bytes are written before, in calls
 * the compiler cannot move it across) until it clears it. The protocol's
 * queues stay main's alone: nothing else to lock. */
#include <lnp/lnp.h>
#include <tm.h>
#include <unistd.h>

#include "link_rcx.h"
#include "lnp_frame.h"

/* The ring keeps one slot empty: RXQ 2 holds one frame, and the main loop
 * takes it within milliseconds, where the next takes 100 ms and up to
 * arrive. */
#define RXQ 2
#define WRITE_TRIES 4

static proto_frame rxq[RXQ];
static volatile qu8 rx_in, rx_out;
static qu8 tx_buf[LNP_PAYLOAD_MAX];
static volatile qu8 tx_len, closing;

static qu8 after(qu8 i)
{
    return (qu8)(i + 1 == RXQ ? 0 : i + 1); /* no divide on the H8/300 */
}

/* One multiply (the H8/300's 8-bit one) for both ends of the queue. */
static proto_frame *slot(qu8 i)
{
    return &rxq[i];
}

static void on_packet(const unsigned char *data, unsigned char len)
{
    qu8 next = after(rx_in);
    if (next == rx_out)
        return; /* full: the protocol retries what is dropped here */
    if (lnp_payload_decode(data, len, slot(rx_in)))
        rx_in = next;
}

/* Called by the scheduler: wake the sender when it has a packet (or the
 * program is ending). */
static wakeup_t packet_waiting(wakeup_t data)
{
    (void)data;
    return (wakeup_t)(tx_len | closing);
}

/* lnp_integrity_write fails now and then (a collision, or its echo check):
 * try again a few times after a short pause, then leave it to the host's
 * retry, which every command and transfer has. */
static int sender(int argc, char **argv)
{
    qu8 i;
    (void)argc;
    (void)argv;
    while (!closing && !shutdown_requested()) {
        wait_event(packet_waiting, 0);
        for (i = 0; tx_len && i < WRITE_TRIES; i++) {
            if (lnp_integrity_write(tx_buf, tx_len) == 0)
                break;
            msleep(5 + 7 * i);
        }
        tx_len = 0;
    }
    return 0;
}

int link_rcx_init(void)
{
    rx_in = 0; /* each on its own: a chained assignment rereads the volatile */
    rx_out = 0;
    tx_len = 0;
    closing = 0;
    lnp_integrity_set_handler(on_packet);
    /* A task id is its task structure's address: above 0x8000 on the RCX,
     * so negative as brickOS's signed tid_t. Only -1 is a failure. */
    return execi(sender, 0, 0, PRIO_NORMAL, LINK_RCX_SENDER_STACK) == -1 ? -1 : 0;
}

void link_rcx_close(void)
{
    closing = 1;
}

int link_rcx_recv(proto_frame *f)
{
    qu8 out = rx_out; /* only this side writes it */
    if (out == rx_in)
        return 0;
    *f = *slot(out);
    rx_out = after(out);
    return 1;
}

int link_rcx_ready(void)
{
    return !tx_len;
}

int link_rcx_send(const proto_frame *f)
{
    qu8 n;
    if (tx_len)
        return 0;
    n = lnp_payload(f, tx_buf);
    tx_len = n; /* the sender's from here (0: nothing to send) */
    return n != 0;
}
