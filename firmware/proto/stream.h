/* Byte-stream framing for serial links, ptys and TCP:
 *   COBS(len | id_hi id_lo | data[len] | crc_hi crc_lo) 00
 * CRC-16/CCITT-FALSE over len, id and data. COBS keeps 0x00 out of the
 * encoded frame, so 0x00 only ever ends a frame: the receiver cuts the
 * stream at each 0x00 and decodes what lies between, and no data inside a
 * frame, damaged or not, can be read as the start of another. A piece
 * that does not decode, whose length byte disagrees with its size, whose
 * id is over 0x7FF or whose CRC fails is dropped whole. */
#ifndef STREAM_H
#define STREAM_H

#include "frame.h"

#define STREAM_END 0x00
#define STREAM_BODY (5 + FRAME_MAX_DATA) /* decoded: len, id, data, crc */
#define STREAM_OVERHEAD 7                /* len, 2 id, 2 crc, COBS code, 00 */
#define STREAM_MAX (STREAM_OVERHEAD + FRAME_MAX_DATA)

typedef struct {
    qu8 mem[STREAM_MAX - 1]; /* the encoded frame, without its 00 */
    qu8 n;
    qu8 overlong; /* more bytes than any frame: skip to the next 00 */
    qu16 bad;     /* pieces dropped */
    qu16 junk;    /* bytes in the pieces dropped */
    frame_sink sink;
    void *ctx;
} stream_rx;

/* Encodes f into out (STREAM_MAX bytes); returns the length, 0 if f is invalid. */
qu8 stream_encode(const proto_frame *f, qu8 *out);
void stream_rx_init(stream_rx *r, frame_sink sink, void *ctx);
/* Feeds bytes; every whole, valid frame goes to the sink. */
void stream_rx_feed(stream_rx *r, const qu8 *data, qu16 len);
/* The line has been quiet a while: the piece under way ends there, as if
 * its 00 had come (a lost 00 then costs no more than its own frame). */
void stream_rx_idle(stream_rx *r);

#endif
