#include "x25519.h"

typedef long long i64; /* C99's and gcc 3.4's; limbs need 64 bits for their products */
typedef i64 gf[16];

static void carry(gf o)
{
    int i;
    i64 c;
    for (i = 0; i < 16; i++) {
        o[i] += 65536;
        c = o[i] >> 16; /* arithmetic shift, as gcc does on every target here */
        if (i < 15)
            o[i + 1] += c - 1;
        else
            o[0] += 38 * (c - 1); /* 2^256 = 38 mod p */
        o[i] -= c * 65536;    /* a multiply: a negative left shift is undefined */
    }
}

static void swap(gf p, gf q, int b) /* b 1: swap, in constant time */
{
    i64 t, m = -(i64)b;
    int i;
    for (i = 0; i < 16; i++) {
        t = m & (p[i] ^ q[i]);
        p[i] ^= t;
        q[i] ^= t;
    }
}

static void pack(qu8 *o, const gf n)
{
    int i, j, b;
    gf m, t;
    for (i = 0; i < 16; i++)
        t[i] = n[i];
    carry(t);
    carry(t);
    carry(t);
    for (j = 0; j < 2; j++) { /* subtract p while that stays non-negative */
        m[0] = t[0] - 0xffed;
        for (i = 1; i < 15; i++) {
            m[i] = t[i] - 0xffff - ((m[i - 1] >> 16) & 1);
            m[i - 1] &= 0xffff;
        }
        m[15] = t[15] - 0x7fff - ((m[14] >> 16) & 1);
        b = (int)((m[15] >> 16) & 1);
        m[14] &= 0xffff;
        swap(t, m, 1 - b);
    }
    for (i = 0; i < 16; i++) {
        o[2 * i] = (qu8)(t[i] & 0xff);
        o[2 * i + 1] = (qu8)((t[i] >> 8) & 0xff);
    }
}

static void add(gf o, const gf a, const gf b)
{
    int i;
    for (i = 0; i < 16; i++)
        o[i] = a[i] + b[i];
}

static void sub(gf o, const gf a, const gf b)
{
    int i;
    for (i = 0; i < 16; i++)
        o[i] = a[i] - b[i];
}

static void mul(gf o, const gf a, const gf b)
{
    i64 t[31];
    int i, j;
    for (i = 0; i < 31; i++)
        t[i] = 0;
    for (i = 0; i < 16; i++)
        for (j = 0; j < 16; j++)
            t[i + j] += a[i] * b[j];
    for (i = 0; i < 15; i++)
        t[i] += 38 * t[i + 16];
    for (i = 0; i < 16; i++)
        o[i] = t[i];
    carry(o);
    carry(o);
}

static void invert(gf o, const gf x) /* x^(p-2) */
{
    gf c;
    int a;
    for (a = 0; a < 16; a++)
        c[a] = x[a];
    for (a = 253; a >= 0; a--) {
        mul(c, c, c);
        if (a != 2 && a != 4)
            mul(c, c, x);
    }
    for (a = 0; a < 16; a++)
        o[a] = c[a];
}

void x25519(qu8 out[X25519_BYTES], const qu8 scalar[X25519_BYTES], const qu8 point[X25519_BYTES])
{
    static const gf a24 = {0xDB41, 1}; /* 121665 */
    qu8 z[32];
    gf x, a, b, c, d, e, f;
    int i, r;
    for (i = 0; i < 32; i++)
        z[i] = scalar[i];
    z[31] = (qu8)((z[31] & 127) | 64);
    z[0] &= 248;
    for (i = 0; i < 16; i++)
        x[i] = point[2 * i] + ((i64)point[2 * i + 1] << 8);
    x[15] &= 0x7fff;
    for (i = 0; i < 16; i++) {
        b[i] = x[i];
        a[i] = c[i] = d[i] = 0;
    }
    a[0] = d[0] = 1;
    for (i = 254; i >= 0; --i) { /* the Montgomery ladder */
        r = (z[i >> 3] >> (i & 7)) & 1;
        swap(a, b, r);
        swap(c, d, r);
        add(e, a, c);
        sub(a, a, c);
        add(c, b, d);
        sub(b, b, d);
        mul(d, e, e);
        mul(f, a, a);
        mul(a, c, a);
        mul(c, b, e);
        add(e, a, c);
        sub(a, a, c);
        mul(b, a, a);
        sub(c, d, f);
        mul(a, c, a24);
        add(a, a, d);
        mul(c, c, a);
        mul(a, d, f);
        mul(d, b, x);
        mul(b, e, e);
        swap(a, b, r);
        swap(c, d, r);
    }
    invert(c, c);
    mul(a, a, c);
    pack(out, a);
}

void x25519_base(qu8 out[X25519_BYTES], const qu8 scalar[X25519_BYTES])
{
    static const qu8 nine[X25519_BYTES] = {9};
    x25519(out, scalar, nine);
}
