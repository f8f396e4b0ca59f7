#include "stream.h"
#include "cobs.h"
#include "crc16.h"

qu8 stream_encode(const proto_frame *f, qu8 *out)
{
    qu8 *body = out + 1, i, n; /* encoded in place */
    if (f->len > FRAME_MAX_DATA || f->id > FRAME_MAX_ID)
        return 0;
    body[0] = f->len;
    body[1] = (qu8)(f->id >> 8);
    body[2] = (qu8)f->id;
    for (i = 0; i < f->len; i++)
        body[3 + i] = f->data[i];
    crc16_append(body, (qu16)(3 + f->len));
    n = cobs_encode(body, (qu8)(5 + f->len), out, STREAM_END);
    out[n] = STREAM_END;
    return (qu8)(n + 1);
}

void stream_rx_init(stream_rx *r, frame_sink sink, void *ctx)
{
    r->n = 0;
    r->overlong = 0;
    r->bad = 0;
    r->junk = 0;
    r->sink = sink;
    r->ctx = ctx;
}

static void drop(stream_rx *r, qu8 n)
{
    r->bad++;
    r->junk = (qu16)(r->junk + n);
}

/* One piece between two 00 bytes. */
static void piece(stream_rx *r)
{
    qu8 body[STREAM_BODY];
    proto_frame f;
    qu8 i;
    int n = cobs_decode(r->mem, r->n, body, STREAM_END);
    if (n < 5 || body[0] > FRAME_MAX_DATA || n != 5 + body[0] || body[1] > (FRAME_MAX_ID >> 8) ||
        !crc16_matches(body, (qu16)(n - 2))) {
        drop(r, r->n);
        return;
    }
    f.len = body[0];
    f.id = (qu16)(((qu16)body[1] << 8) | body[2]);
    for (i = 0; i < f.len; i++)
        f.data[i] = body[3 + i];
    r->sink(r->ctx, &f);
}

void stream_rx_feed(stream_rx *r, const qu8 *data, qu16 len)
{
    qu16 k;
    for (k = 0; k < len; k++) {
        qu8 b = data[k];
        if (b != STREAM_END) {
            if (r->overlong) {
                r->junk++;
            } else if (r->n == sizeof r->mem) {
                r->overlong = 1; /* counted as one piece dropped, every byte junk */
                drop(r, (qu8)(r->n + 1));
                r->n = 0;
            } else {
                r->mem[r->n++] = b;
            }
            continue;
        }
        if (r->n) /* two 00s in a row end nothing */
            piece(r);
        r->n = 0;
        r->overlong = 0;
    }
}

void stream_rx_idle(stream_rx *r)
{
    static const qu8 end = STREAM_END;
    if (r->n || r->overlong)
        stream_rx_feed(r, &end, 1);
}
