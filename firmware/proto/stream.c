#include "stream.h"
#include "crc16.h"

qu8 stream_encode(const proto_frame *f, qu8 *out)
{
    qu8 i;
    if (f->len > FRAME_MAX_DATA || f->id > FRAME_MAX_ID)
        return 0;
    out[0] = STREAM_SOF;
    out[1] = f->len;
    out[2] = (qu8)(f->id >> 8);
    out[3] = (qu8)f->id;
    for (i = 0; i < f->len; i++)
        out[4 + i] = f->data[i];
    crc16_append(out + 1, (qu16)(3 + f->len));
    return (qu8)(STREAM_OVERHEAD + f->len);
}

void stream_rx_init(stream_rx *r, frame_sink sink, void *ctx)
{
    hunt_init(&r->h, r->mem, STREAM_MAX, STREAM_SOF, sink, ctx);
}

/* Parse whatever the buffer holds; a frame found mid-buffer after a resync
 * is delivered and parsing goes on with the bytes behind it. */
static void parse(hunt_buf *h)
{
    while (h->n >= 2) {
        qu8 len = h->buf[1], total, i;
        proto_frame f;
        if (len > FRAME_MAX_DATA || (h->n >= 3 && h->buf[2] > (FRAME_MAX_ID >> 8))) {
            hunt_resync(h);
            continue;
        }
        total = (qu8)(STREAM_OVERHEAD + len);
        if (h->n < total)
            return;
        if (!crc16_matches(h->buf + 1, (qu16)(3 + len))) {
            hunt_resync(h);
            continue;
        }
        f.id = (qu16)(((qu16)h->buf[2] << 8) | h->buf[3]);
        f.len = len;
        for (i = 0; i < len; i++)
            f.data[i] = h->buf[4 + i];
        hunt_drop(h, total);
        h->sink(h->ctx, &f);
    }
}

void stream_rx_feed(stream_rx *r, const qu8 *data, qu16 len)
{
    qu16 k;
    for (k = 0; k < len; k++)
        if (hunt_push(&r->h, data[k]))
            parse(&r->h);
}
