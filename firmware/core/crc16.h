/* CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final
 * XOR; check value 0x29B1), the same as Python's binascii.crc_hqx(d, 0xFFFF). */
#ifndef CRC16_H
#define CRC16_H

#include "qtypes.h"

#define CRC16_INIT 0xFFFFu

qu16 crc16_update(qu16 crc, const qu8 *data, qu16 len);

#endif
