/* Byte-stream framing for serial links, ptys and TCP:
 *   A5 | len | id_hi id_lo | data[len] | crc_hi crc_lo
 * CRC-16/CCITT-FALSE over len, id and data. len <= 64 and id <= 0x7FF are
 * checked before the CRC; any failure drops the start byte and hunts for
 * the next A5 among the bytes already read, so one lost or corrupted byte
 * costs at most the frames it touched. */
#ifndef STREAM_H
#define STREAM_H

#include "hunt.h"

#define STREAM_SOF 0xA5
#define STREAM_OVERHEAD 6
#define STREAM_MAX (STREAM_OVERHEAD + FRAME_MAX_DATA)

typedef struct {
    qu8 mem[STREAM_MAX];
    hunt_buf h; /* h.bad: frames dropped, h.junk: bytes skipped */
} stream_rx;

/* Encodes f into out (STREAM_MAX bytes); returns the length, 0 if f is invalid. */
qu8 stream_encode(const proto_frame *f, qu8 *out);
void stream_rx_init(stream_rx *r, frame_sink sink, void *ctx);
/* Feeds bytes; every whole, valid frame goes to the sink. */
void stream_rx_feed(stream_rx *r, const qu8 *data, qu16 len);

#endif
