#include "crc16.h"

/* Bitwise, no table: 512 bytes of table would not fit the RCX budget. */
qu16 crc16_update(qu16 crc, const qu8 *data, qu16 len)
{
    qu16 i;
    qu8 b;
    for (i = 0; i < len; i++) {
        crc = (qu16)(crc ^ ((qu16)data[i] << 8));
        for (b = 0; b < 8; b++)
            crc = (qu16)((crc & 0x8000u) ? ((qu16)(crc << 1) ^ 0x1021u)
                                         : (qu16)(crc << 1));
    }
    return crc;
}

void crc16_append(qu8 *data, qu16 len)
{
    qu16 crc = crc16_update(CRC16_INIT, data, len);
    data[len] = (qu8)(crc >> 8);
    data[len + 1] = (qu8)crc;
}

int crc16_matches(const qu8 *data, qu16 len)
{
    qu16 crc = crc16_update(CRC16_INIT, data, len);
    return data[len] == (qu8)(crc >> 8) && data[len + 1] == (qu8)crc;
}
