#include "chunks.h"

#include <string.h>
#include <stddef.h> /* after string.h: brickOS's defines NULL without asking */

typedef char next_lies_just_before_map[(offsetof(chunks, map) == offsetof(chunks, next) + 1) ? 1 : -1];

/* One function for every bit of the map: its address is worked out once in
 * the program rather than in each caller (the H8/300 shifts by one bit an
 * instruction). op: 0 reads the bit, CH_SET sets it, CH_CLEAR clears it;
 * each returns the bit as it was. */
#define CH_SET 1
#define CH_CLEAR 2

static qu8 bit_op(const chunks *c, qu8 i, qu8 op)
{
    qu8 *p = (qu8 *)&c->map[i >> 3]; /* op 0 never writes: c may be const */
    qu8 m = (qu8)(1u << (i & 7));
    qu8 was = (qu8)(*p & m);
    if (op & CH_SET)
        *p |= m;
    if (op & CH_CLEAR)
        *p &= (qu8)~m;
    return was;
}

int chunks_begin(chunks *c, qu8 seq, qu16 size, qu8 chunk, qu8 sending)
{
    qu16 left = size;
    qu8 n = 0, i;
    if (chunk < CHUNKS_MIN || size == 0)
        return 0;
    for (;;) { /* size / chunk, rounded up, with no divide */
        if (++n == 0)
            return 0; /* over CHUNKS_MAX (255) chunks */
        if (left <= chunk)
            break;
        left = (qu16)(left - chunk);
    }
    c->size = size;
    c->seq = seq;
    c->chunk = chunk;
    c->n = n;
    memset(&c->next, 0, 1 + sizeof c->map); /* next = 0 and the map emptied, in one */
    if (sending)
        for (i = 0; i < n; i++)
            bit_op(c, i, CH_SET);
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
    bit_op(c, i, CH_SET);
    return 1;
}

/* Missing chunks j, j + 1, ... (at most 16, none from n on) as bits. */
static qu16 missing16(const chunks *c, qu16 j)
{
    qu16 b = 0, m = 1;
    for (; m && j < c->n; j++, m = (qu16)(m << 1))
        if (!bit_op(c, (qu8)j, 0))
            b |= m;
    return b;
}

qu8 chunks_missing(const chunks *c, qu32 *bits)
{
    qu8 first = 0;
    while (first < c->n && bit_op(c, first, 0))
        first++;
    /* bit k: chunk first + 1 + k; the high half first (no shift of the
     * low one's into place then) */
    *bits = (qu32)missing16(c, (qu16)(first + 17)) << 16;
    *bits |= missing16(c, (qu16)(first + 1));
    return first;
}

void chunks_resend(chunks *c, qu8 first, qu32 bits)
{
    qu8 j = first;
    if (first < c->next)
        c->next = first;
    if (first >= c->n)
        return; /* and so is every chunk bits names */
    bit_op(c, first, CH_SET);
    /* bit k: chunk first + 1 + k; j never passes n (at most 255) */
    for (; bits && ++j < c->n; bits >>= 1)
        if (bits & 1)
            bit_op(c, j, CH_SET);
}

int chunks_take(chunks *c, qu8 *i)
{
    qu8 k;
    for (k = c->next; k < c->n; k++)
        if (bit_op(c, k, CH_CLEAR)) {
            c->next = (qu8)(k + 1);
            *i = k;
            return 1;
        }
    c->next = c->n;
    return 0;
}
