#include "lnp_frame.h"
#include <string.h>

#include "cobs.h"
#include "crc16.h"

/* The decoder's plain payload: on the RCX it runs in brickOS's IR
 * handler, whose stack is not ours to spend. Only the decoder uses it
 * (the main loop encodes at the same time, in place). */
static qu8 plain[4 + FRAME_MAX_DATA];

qu8 lnp_payload(const proto_frame *f, qu8 *out)
{
    if (f->len > FRAME_MAX_DATA || f->id > FRAME_MAX_ID)
        return 0;
    out[1] = (qu8)(f->id >> 8);
    out[2] = (qu8)f->id;
    memcpy(out + 3, f->data, f->len);
    crc16_append(out + 1, (qu16)(2 + f->len));
    return cobs_encode(out + 1, (qu8)(4 + f->len), out, LNP_INTEGRITY);
}

int lnp_payload_decode(const qu8 *p, qu8 len, proto_frame *f)
{
    int n;
    if (len < 5 || len > LNP_PAYLOAD_MAX)
        return 0;
    n = cobs_decode(p, len, plain, LNP_INTEGRITY);
    if (n < 4 || plain[0] > (FRAME_MAX_ID >> 8) || !crc16_matches(plain, (qu16)(n - 2)))
        return 0;
    f->id = (qu16)(((qu16)plain[0] << 8) | plain[1]);
    f->len = (qu8)(n - 4);
    memcpy(f->data, plain + 2, f->len);
    return 1;
}
