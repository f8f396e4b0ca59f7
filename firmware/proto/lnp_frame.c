#include "lnp_frame.h"
#include "crc16.h"

qu8 lnp_checksum(const qu8 *data, qu8 len)
{
    qu8 sum = 0xFF, i;
    for (i = 0; i < len; i++)
        sum = (qu8)(sum + data[i]);
    return sum;
}

qu8 lnp_payload(const proto_frame *f, qu8 *out)
{
    qu8 i;
    qu16 crc;
    if (f->len > FRAME_MAX_DATA || f->id > FRAME_MAX_ID)
        return 0;
    out[0] = (qu8)(f->id >> 8);
    out[1] = (qu8)f->id;
    for (i = 0; i < f->len; i++)
        out[2 + i] = f->data[i];
    crc = crc16_update(CRC16_INIT, out, (qu16)(2 + f->len));
    out[2 + f->len] = (qu8)(crc >> 8);
    out[3 + f->len] = (qu8)crc;
    return (qu8)(4 + f->len);
}

int lnp_payload_decode(const qu8 *p, qu8 len, proto_frame *f)
{
    qu8 i, n;
    qu16 crc;
    if (len < 4 || len > 4 + FRAME_MAX_DATA)
        return 0;
    n = (qu8)(len - 4);
    crc = crc16_update(CRC16_INIT, p, (qu16)(2 + n));
    if (p[0] > (FRAME_MAX_ID >> 8) || p[2 + n] != (qu8)(crc >> 8) || p[3 + n] != (qu8)crc)
        return 0;
    f->id = (qu16)(((qu16)p[0] << 8) | p[1]);
    f->len = n;
    for (i = 0; i < n; i++)
        f->data[i] = p[2 + i];
    return 1;
}

qu8 lnp_encode(const proto_frame *f, qu8 *out)
{
    qu8 n = lnp_payload(f, out + 2);
    if (!n)
        return 0;
    out[0] = LNP_INTEGRITY;
    out[1] = n;
    out[2 + n] = lnp_checksum(out, (qu8)(2 + n));
    return (qu8)(3 + n);
}
