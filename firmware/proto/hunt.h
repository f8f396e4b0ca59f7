/* The receive buffer both byte framings share: bytes are kept from a start
 * byte on; a frame that fails its checks loses only its start byte, and the
 * hunt for the next start goes on among the bytes already read. */
#ifndef HUNT_H
#define HUNT_H

#include "frame.h"

typedef struct {
    qu8 *buf;
    qu8 cap;
    qu8 n;
    qu8 sof;
    qu16 bad;  /* candidate frames dropped */
    qu16 junk; /* bytes skipped: outside any candidate, or hunted over after one */
    frame_sink sink;
    void *ctx;
} hunt_buf;

void hunt_init(hunt_buf *h, qu8 *buf, qu8 cap, qu8 sof, frame_sink sink, void *ctx);
/* Appends b if a frame is under way or b starts one; 0 when b was skipped. */
int hunt_push(hunt_buf *h, qu8 b);
/* Drops count bytes and the junk behind them, up to the next start byte. */
void hunt_drop(hunt_buf *h, qu8 count);
void hunt_resync(hunt_buf *h);
/* The line went quiet: a candidate still short of its length never ends. */
#define hunt_pending(h) ((h)->n != 0)

#endif
