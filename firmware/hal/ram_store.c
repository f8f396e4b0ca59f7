#include "ram_store.h"

int ram_store_write(ram_store *s, const qu8 *data, qu16 len)
{
    qu16 i;
    if (len > s->cap)
        return -1;
    for (i = 0; i < len; i++)
        s->mem[i] = data[i];
    s->len = len;
    return 0;
}

int ram_store_read(const ram_store *s, qu8 *data, qu16 len)
{
    qu16 i;
    if (len != s->len)
        return -1;
    for (i = 0; i < len; i++)
        data[i] = s->mem[i];
    return 0;
}
