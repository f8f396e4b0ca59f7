/* Frames inside LNP integrity packets, the only packets brickOS delivers
 * to a program over IR:  F0 | len | payload | chk,
 * chk = (0xFF + sum of all preceding bytes) & 0xFF, payload =
 * COBS(id_hi id_lo data crc_hi crc_lo) with 0xF0 kept out (cobs.h), so a
 * receiver hunting for LNP's start byte after a bad packet, brickOS's
 * included, never finds one inside a payload. CRC-16/CCITT-FALSE over id
 * and data: the LNP sum alone misses many double errors. */
#ifndef LNP_FRAME_H
#define LNP_FRAME_H

#include "hunt.h"

#define LNP_INTEGRITY 0xF0
#define LNP_OVERHEAD 8 /* F0, len, COBS code, 2 id, 2 crc, chk */
#define LNP_PAYLOAD_MAX (5 + FRAME_MAX_DATA)
#define LNP_MAX (LNP_OVERHEAD + FRAME_MAX_DATA)

typedef struct {
    qu8 mem[LNP_MAX];
    hunt_buf h;
} lnp_rx;

qu8 lnp_checksum(const qu8 *data, qu8 len);
/* The LNP payload of a frame (what lnp_integrity_write takes on the RCX),
 * into LNP_PAYLOAD_MAX bytes. */
qu8 lnp_payload(const proto_frame *f, qu8 *out);
/* Payload back to a frame; 0 if its length, id or CRC is wrong (f then
 * holds scratch: it is the decoder's work space). */
int lnp_payload_decode(const qu8 *p, qu8 len, proto_frame *f);
qu8 lnp_encode(const proto_frame *f, qu8 *out);
void lnp_rx_init(lnp_rx *r, frame_sink sink, void *ctx);
void lnp_rx_feed(lnp_rx *r, const qu8 *data, qu16 len);
/* The line has been quiet a while (brickOS's receiver has the same
 * timeout): a candidate still waiting for the bytes its damaged length
 * promised is dropped, and the frames behind it are taken. */
void lnp_rx_idle(lnp_rx *r);

#endif
