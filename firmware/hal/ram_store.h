/* A persistent store kept in RAM, for ports whose program memory survives
 * (the RCX) or that save it elsewhere (the host). The blob carries its own
 * CRC (app/store.c); this only holds the bytes and their length. */
#ifndef RAM_STORE_H
#define RAM_STORE_H

#include "qtypes.h"

typedef struct {
    qu8 *mem;
    qu16 cap;
    qu16 len; /* 0xFFFF or anything but the read length: nothing stored */
} ram_store;

int ram_store_write(ram_store *s, const qu8 *data, qu16 len);
int ram_store_read(const ram_store *s, qu8 *data, qu16 len);

#endif
