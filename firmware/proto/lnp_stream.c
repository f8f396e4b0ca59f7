/* LNP integrity packets on a byte stream (the IR tower's side): brickOS
 * frames and checks them itself on the RCX, so only hosts build this. */
#include "lnp_frame.h"

qu8 lnp_checksum(const qu8 *data, qu8 len)
{
    qu8 sum = 0xFF, i;
    for (i = 0; i < len; i++)
        sum = (qu8)(sum + data[i]);
    return sum;
}

qu8 lnp_encode(const proto_frame *f, qu8 *out)
{
    qu8 n = lnp_payload(f, out + 2);
    if (!n)
        return 0;
    out[0] = LNP_INTEGRITY;
    out[1] = n;
    out[2 + n] = lnp_checksum(out, (qu8)(2 + n));
    return (qu8)(3 + n);
}

void lnp_rx_init(lnp_rx *r, frame_sink sink, void *ctx)
{
    hunt_init(&r->h, r->mem, LNP_MAX, LNP_INTEGRITY, sink, ctx);
}

static void parse(hunt_buf *h)
{
    while (h->n >= 2) {
        qu8 len = h->buf[1], total;
        proto_frame f;
        if (len < 5 || len > LNP_PAYLOAD_MAX) {
            hunt_resync(h);
            continue;
        }
        total = (qu8)(3 + len);
        if (h->n < total)
            return;
        if (lnp_checksum(h->buf, (qu8)(2 + len)) != h->buf[2 + len] ||
            !lnp_payload_decode(h->buf + 2, len, &f)) {
            /* A whole candidate that fails is dropped whole: a packet
             * placed inside its bytes (a table's data can hold one, less
             * its F0, which one damaged byte then supplies) is not read. */
            h->bad++;
            hunt_drop(h, total);
            continue;
        }
        hunt_drop(h, total);
        h->sink(h->ctx, &f);
    }
}

void lnp_rx_feed(lnp_rx *r, const qu8 *data, qu16 len)
{
    qu16 k;
    for (k = 0; k < len; k++)
        if (hunt_push(&r->h, data[k]))
            parse(&r->h);
}

void lnp_rx_idle(lnp_rx *r)
{
    while (hunt_pending(&r->h)) {
        hunt_resync(&r->h);
        parse(&r->h);
    }
}
