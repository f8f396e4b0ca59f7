#include "msg_codec.h"

/* Byte by byte: the H8/300 has no 32-bit registers, and 32-bit shifts in a
 * bit loop cost more code than this whole file. */

/* A struct member's byte that holds value bits 8j..8j+7. */
static qu8 *vbyte(qu8 *member, qu8 size, qu8 j)
{
    static const qu16 one = 1;
    return member + (*(const qu8 *)&one ? j : (qu8)(size - 1 - j));
}

static qu8 top_mask(qu8 bits)
{
    return (qu8)(bits & 7 ? (1u << (bits & 7)) - 1u : 0xFFu);
}

int msg_pack(const msg_layout *m, const void *src, qu8 *dst, qu16 size)
{
    const msg_field *f = m->fields;
    qu8 i, j, n;
    if (size < m->length)
        return -1;
    for (i = 0; i < m->length; i++)
        dst[i] = 0;
    for (i = 0; i < m->n_fields; i++, f++) {
        n = (qu8)((f->bits + 7) >> 3);
        for (j = 0; j < n; j++)
            dst[f->byte + j] = *vbyte((qu8 *)src + f->offset, f->size, j);
        dst[f->byte + n - 1] &= top_mask(f->bits);
    }
    return m->length;
}

int msg_unpack(const msg_layout *m, void *dst, const qu8 *src, qu16 size)
{
    const msg_field *f = m->fields;
    qu8 i, j, n;
    if (size < m->length)
        return -1;
    for (i = 0; i < m->n_fields; i++, f++) {
        qu8 *member = (qu8 *)dst + f->offset;
        n = (qu8)((f->bits + 7) >> 3);
        for (j = 0; j < f->size; j++)
            *vbyte(member, f->size, j) = j < n ? src[f->byte + j] : 0;
        *vbyte(member, f->size, (qu8)(n - 1)) &= top_mask(f->bits);
    }
    return 0;
}
