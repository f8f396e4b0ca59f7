/* One table-driven codec for every bus message. protocol/gen.py writes a
 * layout per DBC message (where each signal sits in the struct and on the
 * wire); these two functions do the bits. One engine and a few bytes of
 * table per message instead of a function per message: the difference is
 * over a kilobyte on the RCX. */
#ifndef MSG_CODEC_H
#define MSG_CODEC_H

#include "qtypes.h"

typedef struct {
    qu8 offset; /* of the struct member */
    qu8 size;   /* member's bytes: 1, 2 or 4 (a signed signal fills its
                 * member exactly, so no sign extension: gen.py checks) */
    qu8 byte;   /* the signal's first byte on the wire (signals start on a
                 * byte and are little-endian, DBC @1: gen.py checks) */
    qu8 bits;   /* 1..32 */
} msg_field;

typedef struct {
    const msg_field *fields;
    qu8 n_fields;
    qu8 length; /* bytes on the wire */
} msg_layout;

/* Zeroes dst[0..length) and writes the signals; returns length, or -1 when
 * size is smaller than that (nothing written). Bits above a signal's width
 * are dropped. */
int msg_pack(const msg_layout *m, const void *src, qu8 *dst, qu16 size);
/* 0, or -1 when size is shorter than the message (dst untouched). */
int msg_unpack(const msg_layout *m, void *dst, const qu8 *src, qu16 size);

#endif
