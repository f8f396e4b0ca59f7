#include "crc16.h"

/* Bitwise, no table: 512 bytes of table would not fit the RCX budget. */
qu16 crc16_update(qu16 crc, const qu8 *data, qu16 len)
{
    const qu8 *end = data + len;
    qu8 b;
    while (data != end) {
        crc = (qu16)(crc ^ ((qu16)*data++ << 8));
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

/* Unreflected, with no final XOR: the CRC run on over the two CRC bytes
 * themselves ends at 0 exactly when they are data's CRC (the last 16 shifts
 * map the register XOR those bytes one-to-one, 0 to 0). */
int crc16_matches(const qu8 *data, qu16 len)
{
    return crc16_update(CRC16_INIT, data, (qu16)(len + 2)) == 0;
}
