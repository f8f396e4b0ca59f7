#include "sha256.h"

static const qu32 K[64] = {
    0x428a2f98UL, 0x71374491UL, 0xb5c0fbcfUL, 0xe9b5dba5UL, 0x3956c25bUL, 0x59f111f1UL, 0x923f82a4UL, 0xab1c5ed5UL,
    0xd807aa98UL, 0x12835b01UL, 0x243185beUL, 0x550c7dc3UL, 0x72be5d74UL, 0x80deb1feUL, 0x9bdc06a7UL, 0xc19bf174UL,
    0xe49b69c1UL, 0xefbe4786UL, 0x0fc19dc6UL, 0x240ca1ccUL, 0x2de92c6fUL, 0x4a7484aaUL, 0x5cb0a9dcUL, 0x76f988daUL,
    0x983e5152UL, 0xa831c66dUL, 0xb00327c8UL, 0xbf597fc7UL, 0xc6e00bf3UL, 0xd5a79147UL, 0x06ca6351UL, 0x14292967UL,
    0x27b70a85UL, 0x2e1b2138UL, 0x4d2c6dfcUL, 0x53380d13UL, 0x650a7354UL, 0x766a0abbUL, 0x81c2c92eUL, 0x92722c85UL,
    0xa2bfe8a1UL, 0xa81a664bUL, 0xc24b8b70UL, 0xc76c51a3UL, 0xd192e819UL, 0xd6990624UL, 0xf40e3585UL, 0x106aa070UL,
    0x19a4c116UL, 0x1e376c08UL, 0x2748774cUL, 0x34b0bcb5UL, 0x391c0cb3UL, 0x4ed8aa4aUL, 0x5b9cca4fUL, 0x682e6ff3UL,
    0x748f82eeUL, 0x78a5636fUL, 0x84c87814UL, 0x8cc70208UL, 0x90befffaUL, 0xa4506cebUL, 0xbef9a3f7UL, 0xc67178f2UL,
};

#define ROR(x, n) (((x) >> (n)) | ((x) << (32 - (n))))

static void compress(sha256_ctx *c)
{
    qu32 w[64], s[8], t1, t2;
    qu8 i;
    for (i = 0; i < 16; i++)
        w[i] = ((qu32)c->block[4 * i] << 24) | ((qu32)c->block[4 * i + 1] << 16) |
               ((qu32)c->block[4 * i + 2] << 8) | c->block[4 * i + 3];
    for (i = 16; i < 64; i++) {
        t1 = ROR(w[i - 2], 17) ^ ROR(w[i - 2], 19) ^ (w[i - 2] >> 10);
        t2 = ROR(w[i - 15], 7) ^ ROR(w[i - 15], 18) ^ (w[i - 15] >> 3);
        w[i] = w[i - 16] + t2 + w[i - 7] + t1;
    }
    for (i = 0; i < 8; i++)
        s[i] = c->h[i];
    for (i = 0; i < 64; i++) {
        t1 = s[7] + (ROR(s[4], 6) ^ ROR(s[4], 11) ^ ROR(s[4], 25)) + ((s[4] & s[5]) ^ (~s[4] & s[6])) + K[i] + w[i];
        t2 = (ROR(s[0], 2) ^ ROR(s[0], 13) ^ ROR(s[0], 22)) + ((s[0] & s[1]) ^ (s[0] & s[2]) ^ (s[1] & s[2]));
        s[7] = s[6];
        s[6] = s[5];
        s[5] = s[4];
        s[4] = s[3] + t1;
        s[3] = s[2];
        s[2] = s[1];
        s[1] = s[0];
        s[0] = t1 + t2;
    }
    for (i = 0; i < 8; i++)
        c->h[i] += s[i];
}

void sha256_begin(sha256_ctx *c)
{
    static const qu32 h0[8] = {0x6a09e667UL, 0xbb67ae85UL, 0x3c6ef372UL, 0xa54ff53aUL,
                               0x510e527fUL, 0x9b05688cUL, 0x1f83d9abUL, 0x5be0cd19UL};
    qu8 i;
    for (i = 0; i < 8; i++)
        c->h[i] = h0[i];
    c->total_lo = c->total_hi = 0;
    c->n = 0;
}

void sha256_update(sha256_ctx *c, const qu8 *data, qu16 len)
{
    while (len--) {
        c->block[c->n++] = *data++;
        if (++c->total_lo == 0)
            c->total_hi++;
        if (c->n == 64) {
            compress(c);
            c->n = 0;
        }
    }
}

void sha256_final(sha256_ctx *c, qu8 out[SHA256_BYTES])
{
    qu32 bits_hi = (c->total_hi << 3) | (c->total_lo >> 29), bits_lo = c->total_lo << 3;
    qu8 i;
    c->block[c->n++] = 0x80;
    if (c->n > 56) {
        while (c->n < 64)
            c->block[c->n++] = 0;
        compress(c);
        c->n = 0;
    }
    while (c->n < 56)
        c->block[c->n++] = 0;
    for (i = 0; i < 4; i++) {
        c->block[56 + i] = (qu8)(bits_hi >> (24 - 8 * i));
        c->block[60 + i] = (qu8)(bits_lo >> (24 - 8 * i));
    }
    compress(c);
    for (i = 0; i < 32; i++)
        out[i] = (qu8)(c->h[i >> 2] >> (24 - 8 * (i & 3)));
}
