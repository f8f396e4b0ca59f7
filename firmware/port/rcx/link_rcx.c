/* The RCX's host link: protocol frames inside LNP integrity packets.
 * brickOS calls the handler from its IR interrupt, so it only queues the
 * decoded frame; the main loop hands queued frames to the protocol. */
#include <lnp/lnp.h>
#include <unistd.h>

#include "link_rcx.h"
#include "lnp_frame.h"

#define RXQ 3
#define WRITE_TRIES 4

static proto_frame rxq[RXQ];
static volatile qu8 rx_in, rx_out;

static qu8 after(qu8 i)
{
    return (qu8)(i + 1 == RXQ ? 0 : i + 1); /* no divide on the H8/300 */
}

static void on_packet(const unsigned char *data, unsigned char len)
{
    qu8 next = after(rx_in);
    if (next == rx_out)
        return; /* full: the protocol retries what is dropped here */
    if (lnp_payload_decode(data, len, &rxq[rx_in]))
        rx_in = next;
}

void link_rcx_init(void)
{
    rx_in = rx_out = 0;
    lnp_integrity_set_handler(on_packet);
}

int link_rcx_recv(proto_frame *f)
{
    if (rx_out == rx_in)
        return 0;
    *f = rxq[rx_out];
    rx_out = after(rx_out);
    return 1;
}

/* lnp_integrity_write fails now and then (a collision, or its echo check):
 * try again a few times after a short pause, then leave it to the host's
 * retry, which every command and transfer has. */
int link_rcx_send(const proto_frame *f)
{
    static qu8 buf[4 + FRAME_MAX_DATA];
    qu8 n = lnp_payload(f, buf), i;
    if (!n)
        return 0;
    for (i = 0; i < WRITE_TRIES; i++) {
        if (lnp_integrity_write(buf, n) == 0)
            return 1;
        msleep(5 + 7 * i);
    }
    return 0;
}
