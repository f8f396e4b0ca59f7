/* Chunked transfers with selective repeat, for links that lose and damage
 * frames (IR above all). A transfer of size bytes is cut into chunks of
 * `chunk` bytes, each in a frame of its own with its index; the receiver
 * keeps a bitmap of what arrived and tells the sender (XferState) or asks
 * it (XferResend) for what is missing, from the first missing chunk on, so
 * a lost frame costs that frame again and never the whole transfer. The
 * data itself stays in the caller's buffer (the ISO-TP buffers: a brick
 * runs one transfer of a kind at a time). */
#ifndef CHUNKS_H
#define CHUNKS_H

#include "qtypes.h"

#define CHUNKS_MIN 4
#define CHUNKS_MAX 255                     /* chunk indices are one byte */
#define CHUNKS_MAP ((CHUNKS_MAX + 7) / 8) /* bits, one a chunk */

typedef struct {
    qu16 size;  /* bytes in the transfer */
    qu8 seq;    /* the transfer's, from XferBegin */
    qu8 chunk;  /* data bytes a chunk */
    qu8 n;      /* chunks: size / chunk rounded up */
    qu8 active; /* 1 from begin until done (receiving) or replaced (sending) */
    qu8 next;   /* sending: where the search for the next chunk to send starts */
    qu8 map[CHUNKS_MAP]; /* receiving: bit i, chunk i is in; sending: chunk i is to go */
} chunks;

/* 0 when size or chunk does not fit: at most 255 chunks, of CHUNKS_MIN and up. */
int chunks_begin(chunks *c, qu8 seq, qu16 size, qu8 chunk, qu8 sending);
/* Where chunk i lives in the buffer, and its length. */
qu16 chunks_at(const chunks *c, qu8 i);
qu8 chunks_len(const chunks *c, qu8 i);
/* Receiving: chunk i arrived whole (its length checked); 0 if it does not belong. */
int chunks_got(chunks *c, qu8 i, qu8 len);
/* Receiving: the first missing chunk (n when all are in) and in *bits the
 * 32 after it (bit k: chunk first + 1 + k is missing). */
qu8 chunks_missing(const chunks *c, qu32 *bits);
/* Sending: mark chunk first and the ones bits names to go again. */
void chunks_resend(chunks *c, qu8 first, qu32 bits);
/* Sending: the next chunk to go, its bit cleared; 0 when none is left. */
int chunks_take(chunks *c, qu8 *i);

#endif
