/* A persistent store kept in memory, for ports whose memory survives (the
 * RCX's program text) or that save it elsewhere (the host, to a file).
 * The length travels in the memory with the bytes, so memory that survives
 * is all a port needs; memory never written (all zero) holds nothing. The
 * blob carries its own CRC (app/store.c): this only keeps bytes. */
#ifndef RAM_STORE_H
#define RAM_STORE_H

#include "qtypes.h"

#define RAM_STORE_HEAD 2 /* the stored length, big-endian */

typedef struct {
    qu8 *mem;  /* RAM_STORE_HEAD + cap bytes */
    qu16 cap;
} ram_store;

/* 0, or -1 when len is over cap (what was stored stays). Not in a build
 * with RAM_STORE_IN_PLACE (the RCX's: begin and end alone). */
int ram_store_write(const ram_store *s, const qu8 *data, qu16 len);
/* 0, or -1 unless exactly len bytes are stored (data untouched). */
int ram_store_read(const ram_store *s, qu8 *data, qu16 len);
/* In place (hal.h's hal_store_begin / hal_store_end): the bytes to write,
 * nothing stored meanwhile; then len of them are stored (-1: over cap). */
qu8 *ram_store_begin(const ram_store *s);
int ram_store_end(const ram_store *s, qu16 len);
/* Bytes stored (0: nothing, or a length the memory cannot hold). */
qu16 ram_store_len(const ram_store *s);
/* The stored bytes, for a port that saves or loads them elsewhere. */
#define ram_store_bytes(s) ((s)->mem + RAM_STORE_HEAD)
void ram_store_set_len(const ram_store *s, qu16 len);

#endif
