#include "mac.h"

/* The permutation works on 16-bit halves (w[2i] the low half of word i,
 * w[2i + 1] the high one): gcc 3.4 for the H8/300 compiles 32-bit
 * rotations and pointer-held 32-bit words into long, slow code, and 16-bit
 * operations into single instructions.
 *
 * A Chaskey round is four steps of one shape, a += b; b = rotl(b, n) ^ a,
 * on the words (a, b) = (0, 1), (2, 3), (0, 3), (2, 1) with n = 5, 8, 13,
 * 7; the first and last also turn a by 16, which is swapping its halves.
 * One step function called four times keeps the code small (MAC.md).
 * Each rotation is a turn by 8 or 16 (moving bytes or halves) and then 0
 * to 3 one-bit turns to the right: 5 = 8 - 3, 8 = 8 - 0, 13 = 16 - 3,
 * 7 = 8 - 1. turn holds that count, plus TURN16 for a turn by 16. The
 * count is fixed by the step, never by data: the time is constant. */
#define TURN16 4u

static void step(qu16 *a, qu16 *b, qu8 turn)
{
    qu16 lo, hi, t;
    lo = (qu16)(a[0] + b[0]);
    /* The carry out of the low halves from their top bits: gcc compiles
     * lo < b[0] into a branch on the H8/300, and so a time that depends
     * on the data. */
    t = (qu16)(((a[0] & b[0]) | ((a[0] | b[0]) & (qu16)~lo)) >> 15);
    a[1] = (qu16)(a[1] + b[1] + t);
    a[0] = lo;
    lo = b[0];
    hi = b[1];
    if (turn & TURN16) {
        t = lo;
        lo = hi;
        hi = t;
    } else {
        t = lo;
        lo = (qu16)((lo << 8) | (hi >> 8));
        hi = (qu16)((hi << 8) | (t >> 8));
    }
    for (turn &= 3; turn; turn--) {
        t = lo;
        lo = (qu16)((lo >> 1) | (hi << 15));
        hi = (qu16)((hi >> 1) | (t << 15));
    }
    b[0] = (qu16)(lo ^ a[0]);
    b[1] = (qu16)(hi ^ a[1]);
}

static void swap_halves(qu16 *a)
{
    qu16 t = a[0];
    a[0] = a[1];
    a[1] = t;
}

static void permute(qu8 s[16])
{
    qu16 w[8], *p = w;
    qu8 *q = s, r, i;
    for (i = 8; i; i--, q += 2)
        *p++ = (qu16)(q[0] | ((qu16)q[1] << 8));
    for (r = 0; r < MAC_ROUNDS; r++) {
        step(w, w + 2, 3);                /* v0 += v1, v1 = rotl(v1, 5) ^ v0 */
        swap_halves(w);                   /* v0 = rotl(v0, 16) */
        step(w + 4, w + 6, 0);            /* v2 += v3, v3 = rotl(v3, 8) ^ v2 */
        step(w, w + 6, TURN16 | 3);       /* v0 += v3, v3 = rotl(v3, 13) ^ v0 */
        step(w + 4, w + 2, 1);            /* v2 += v1, v1 = rotl(v1, 7) ^ v2 */
        swap_halves(w + 4);               /* v2 = rotl(v2, 16) */
    }
    for (i = 8, p = w, q = s; i; i--, q += 2) {
        q[0] = (qu8)*p;
        q[1] = (qu8)(*p++ >> 8);
    }
}

/* Doubling in GF(2^128) mod x^128 + x^7 + x^2 + x + 1 of the little-endian
 * 128-bit number; the reduction is masked, not branched on, so the key's
 * top bit leaves no trace in the timing. */
static void times_two(qu8 out[16], const qu8 in[16])
{
    qu8 carry = (qu8)(0x87u & (0u - (unsigned)(in[15] >> 7)));
    qu8 n = 16, b;
    while (n--) {
        b = *in++;
        *out++ = (qu8)((b << 1) ^ carry);
        carry = (qu8)(b >> 7);
    }
}

/* d = x ^ y over 16 bytes (x or y may be d). */
static void xor16(qu8 *d, const qu8 *x, const qu8 *y)
{
    qu8 n = 16;
    while (n--)
        *d++ = (qu8)(*x++ ^ *y++);
}

static void copy16(qu8 *d, const qu8 *x)
{
    qu8 n = 16;
    while (n--)
        *d++ = *x++;
}

void mac_key_setup(mac_key *k, const qu8 key[MAC_KEY_BYTES])
{
    copy16(k->k, key);
    times_two(k->k1, k->k);
    times_two(k->k2, k->k1);
}

void mac_begin(mac_ctx *c, const mac_key *k)
{
    copy16(c->s, k->k);
    c->key = k;
    c->n = 0;
}

void mac_update(mac_ctx *c, const qu8 *msg, qu16 len)
{
    qu8 n = c->n; /* in a register, not the context, while the bytes go in */
    for (; len; len--) {
        if (n == 16) {
            permute(c->s);
            n = 0;
        }
        c->s[n++] ^= *msg++;
    }
    c->n = n;
}

void mac_final(const mac_ctx *c, qu8 tag[MAC_TAG_BYTES])
{
    /* A full last block (never the empty message: n is 0 then) takes K1;
     * a short one its 0x01 pad and K2. The branch is on the length only. */
    const qu8 *l = c->n == 16 ? c->key->k1 : c->key->k2;
    xor16(tag, c->s, l);
    if (c->n < 16)
        tag[c->n] ^= 0x01;
    permute(tag);
    xor16(tag, tag, l);
}

#ifndef MAC_NO_ONE_SHOT /* a program that only signs frames (tonyq) leaves it out */
void mac_tag(const mac_key *k, const qu8 *msg, qu16 len, qu8 tag[MAC_TAG_BYTES])
{
    mac_ctx c;
    mac_begin(&c, k);
    mac_update(&c, msg, len);
    mac_final(&c, tag);
}
#endif

int mac_equal(const qu8 *a, const qu8 *b, qu8 n)
{
    qu8 d = 0;
    while (n--)
        d |= (qu8)(*a++ ^ *b++);
    /* (d - 1) >> 8 is 1 only for d == 0: no data-dependent branch. */
    return (int)((((qu16)d - 1u) >> 8) & 1u);
}
