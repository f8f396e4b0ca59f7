#include <string.h>

#include "ram_store.h"

qu16 ram_store_len(const ram_store *s)
{
    qu16 len = (qu16)(((qu16)s->mem[0] << 8) | s->mem[1]);
    return len <= s->cap ? len : 0;
}

void ram_store_set_len(const ram_store *s, qu16 len)
{
    qu8 *m = s->mem; /* once: the first store could, for all gcc knows, change s->mem */
    m[0] = (qu8)(len >> 8);
    m[1] = (qu8)len;
}

qu8 *ram_store_begin(const ram_store *s)
{
    ram_store_set_len(s, 0);
    return s->mem + RAM_STORE_HEAD;
}

int ram_store_end(const ram_store *s, qu16 len)
{
    if (len > s->cap)
        return -1;
    ram_store_set_len(s, len);
    return 0;
}

/* Copies in and out, for ports that keep their store elsewhere (the
 * host's hal_mem); the RCX works in place alone (RAM_STORE_IN_PLACE). */
#ifndef RAM_STORE_IN_PLACE
int ram_store_write(const ram_store *s, const qu8 *data, qu16 len)
{
    if (len > s->cap)
        return -1;
    /* no length while the bytes change: a reset halfway leaves "nothing
     * stored", never a length over half-written bytes */
    ram_store_set_len(s, 0);
    memcpy(s->mem + RAM_STORE_HEAD, data, len);
    ram_store_set_len(s, len);
    return 0;
}

int ram_store_read(const ram_store *s, qu8 *data, qu16 len)
{
    if (len == 0 || ram_store_len(s) != len)
        return -1;
    memcpy(data, s->mem + RAM_STORE_HEAD, len);
    return 0;
}
#endif
