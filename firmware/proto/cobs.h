/* Consistent Overhead Byte Stuffing (Cheshire and Baker, 1999), with the
 * byte to keep out of the output as a parameter: the plain code is XORed
 * with `avoid`, so the output never holds that byte. The stream framing
 * keeps 0x00 out (it ends every frame); LNP payloads keep 0xF0 out (LNP's
 * start byte), so no frame's data can ever be read as a frame start.
 * One code byte per block of up to 254 data bytes: frames here are at
 * most COBS_MAX_IN bytes, so the cost is exactly one byte. */
#ifndef COBS_H
#define COBS_H

#include "qtypes.h"

#define COBS_MAX_IN 253

/* in[0..n) -> out[0..n + 1); returns n + 1, or 0 if n > COBS_MAX_IN.
 * in may be out + 1: each byte is read before its place is written, so a
 * frame is encoded in place, with no second buffer. */
qu8 cobs_encode(const qu8 *in, qu8 n, qu8 *out, qu8 avoid);
/* out gets at most n - 1 bytes. Returns the decoded length (0 for no
 * input), or -1 if the input is not a well-formed encoding: an `avoid`
 * byte inside it, or a code that runs past the end. Python's
 * cobs.cobs.decode accepts and refuses the same inputs. */
int cobs_decode(const qu8 *in, qu8 n, qu8 *out, qu8 avoid);

#endif
