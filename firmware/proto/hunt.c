#include "hunt.h"

void hunt_init(hunt_buf *h, qu8 *buf, qu8 cap, qu8 sof, frame_sink sink, void *ctx)
{
    h->buf = buf;
    h->cap = cap;
    h->n = 0;
    h->sof = sof;
    h->bad = 0;
    h->junk = 0;
    h->sink = sink;
    h->ctx = ctx;
}

int hunt_push(hunt_buf *h, qu8 b)
{
    if (h->n == 0 && b != h->sof) {
        h->junk++;
        return 0;
    }
    if (h->n >= h->cap) /* parsers never let this happen; stay in bounds */
        hunt_resync(h);
    h->buf[h->n++] = b;
    return 1;
}

/* What follows a frame or a failed candidate up to the next start byte is
 * junk, never a candidate: a frame whose start byte was damaged is lost,
 * not read from wherever it happens to begin. */
void hunt_drop(hunt_buf *h, qu8 count)
{
    qu8 i;
    while (count < h->n && h->buf[count] != h->sof) {
        count++;
        h->junk++;
    }
    for (i = count; i < h->n; i++)
        h->buf[i - count] = h->buf[i];
    h->n = (qu8)(h->n - count);
}

void hunt_resync(hunt_buf *h)
{
    h->bad++;
    hunt_drop(h, 1);
}
