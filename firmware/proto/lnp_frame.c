#include "lnp_frame.h"
#include <string.h>

#include "crc16.h"

qu8 lnp_payload(const proto_frame *f, qu8 *out)
{
    if (f->len > FRAME_MAX_DATA || f->id > FRAME_MAX_ID)
        return 0;
    out[0] = (qu8)(f->id >> 8);
    out[1] = (qu8)f->id;
    memcpy(out + 2, f->data, f->len);
    crc16_append(out, (qu16)(2 + f->len));
    return (qu8)(4 + f->len);
}

int lnp_payload_decode(const qu8 *p, qu8 len, proto_frame *f)
{
    qu8 n = (qu8)(len - 4);
    if (len < 4 || len > 4 + FRAME_MAX_DATA || p[0] > (FRAME_MAX_ID >> 8) || !crc16_matches(p, (qu16)(2 + n)))
        return 0;
    f->id = (qu16)(((qu16)p[0] << 8) | p[1]);
    f->len = n;
    memcpy(f->data, p + 2, n);
    return 1;
}
