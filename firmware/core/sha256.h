/* SHA-256 (FIPS 180-4), for pairing: the commitment-free key exchange's
 * masks and the key it derives (app/pair.c). Not used per frame: frames
 * are signed with Chaskey-12 (mac.h). Built for the host and the ARM; the
 * RCX, which pairs at flash time, leaves it out (its cost there: make sizes). */
#ifndef SHA256_H
#define SHA256_H

#include "qtypes.h"

#define SHA256_BYTES 32

typedef struct {
    qu32 h[8];
    qu8 block[64];
    qu32 total_lo, total_hi; /* bytes so far, 64 bits in two words (no 64-bit type on every target) */
    qu8 n;                   /* bytes in block */
} sha256_ctx;

void sha256_begin(sha256_ctx *c);
void sha256_update(sha256_ctx *c, const qu8 *data, qu16 len);
void sha256_final(sha256_ctx *c, qu8 out[SHA256_BYTES]);

#endif
