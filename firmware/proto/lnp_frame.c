#include "lnp_frame.h"
#include <string.h>

#include "cobs.h"
#include "crc16.h"

/* The decoder works in the frame it fills: on the RCX it runs in brickOS's
 * IR handler, whose stack is not ours to spend, and a buffer of its own
 * would cost 68 bytes of the brick's RAM. The plain payload (id, data,
 * CRC) is as long as the frame itself. */
typedef char frame_holds_a_plain_payload[(sizeof(proto_frame) >= 4 + FRAME_MAX_DATA) ? 1 : -1];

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
    qu8 *plain = (qu8 *)f, i;
    qu16 id;
    if (len < 5 || len > LNP_PAYLOAD_MAX)
        return 0;
    n = cobs_decode(p, len, plain, LNP_INTEGRITY);
    if (n < 4 || plain[0] > (FRAME_MAX_ID >> 8) || !crc16_matches(plain, (qu16)(n - 2)))
        return 0;
    id = (qu16)(((qu16)plain[0] << 8) | plain[1]);
    /* the data from plain + 2 to f->data, from the end: the two overlap */
    for (i = (qu8)(n - 4); i > 0; i--)
        f->data[i - 1] = plain[2 + i - 1];
    f->id = id;
    f->len = (qu8)(n - 4);
    return 1;
}
