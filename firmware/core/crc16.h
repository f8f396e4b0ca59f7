/* CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final
 * XOR; check value 0x29B1), the same as Python's binascii.crc_hqx(d, 0xFFFF). */
#ifndef CRC16_H
#define CRC16_H

#include "qtypes.h"

#define CRC16_INIT 0xFFFFu

qu16 crc16_update(qu16 crc, const qu8 *data, qu16 len);
/* The CRC of data[0..len) written big-endian at data[len], data[len + 1]
 * (how every blob, transfer and frame here carries it). */
void crc16_append(qu8 *data, qu16 len);
/* 1 when data[len], data[len + 1] hold that CRC. */
int crc16_matches(const qu8 *data, qu16 len);

#endif
