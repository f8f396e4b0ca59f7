#include "chunks.h"

#include <string.h>

#define BIT(c, i) ((c)->map[(i) >> 3] & (qu8)(1u << ((i) & 7)))
#define SET(c, i) ((c)->map[(i) >> 3] |= (qu8)(1u << ((i) & 7)))
#define CLEAR(c, i) ((c)->map[(i) >> 3] &= (qu8)~(1u << ((i) & 7)))

int chunks_begin(chunks *c, qu8 seq, qu16 size, qu8 chunk, qu8 sending)
{
    qu16 n = 0, left = size;
    qu8 i;
    if (chunk < CHUNKS_MIN || size == 0)
        return 0;
    while (left) { /* size / chunk, rounded up, with no divide */
        left = left > chunk ? (qu16)(left - chunk) : 0;
        if (++n > CHUNKS_MAX)
            return 0;
    }
    c->size = size;
    c->seq = seq;
    c->chunk = chunk;
    c->n = (qu8)n;
    c->next = 0;
    memset(c->map, 0, sizeof c->map);
    if (sending)
        for (i = 0; i < c->n; i++)
            SET(c, i);
    c->active = 1;
    return 1;
}

qu16 chunks_at(const chunks *c, qu8 i)
{
    qu16 at = 0;
    for (; i; i--) /* no multiply either: the H8/300 does it in a ROM routine */
        at = (qu16)(at + c->chunk);
    return at;
}

qu8 chunks_len(const chunks *c, qu8 i)
{
    qu16 left = (qu16)(c->size - chunks_at(c, i));
    return (qu8)(left < c->chunk ? left : c->chunk);
}

int chunks_got(chunks *c, qu8 i, qu8 len)
{
    if (!c->active || i >= c->n || len != chunks_len(c, i))
        return 0;
    SET(c, i);
    return 1;
}

qu8 chunks_missing(const chunks *c, qu32 *bits)
{
    qu8 first = 0, k;
    *bits = 0;
    while (first < c->n && BIT(c, first))
        first++;
    for (k = 0; k < 32 && first + 1 + k < c->n; k++)
        if (!BIT(c, first + 1 + k))
            *bits |= (qu32)1 << k;
    return first;
}

void chunks_resend(chunks *c, qu8 first, qu32 bits)
{
    qu8 k;
    if (first < c->n)
        SET(c, first);
    for (k = 0; k < 32; k++)
        if ((bits >> k & 1) && first + 1 + k < c->n)
            SET(c, first + 1 + k);
    if (first < c->next)
        c->next = first;
}

int chunks_take(chunks *c, qu8 *i)
{
    qu8 k;
    for (k = c->next; k < c->n; k++)
        if (BIT(c, k)) {
            CLEAR(c, k);
            c->next = (qu8)(k + 1);
            *i = k;
            return 1;
        }
    c->next = c->n;
    return 0;
}
