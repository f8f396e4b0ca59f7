/* X25519 (RFC 7748): the Diffie-Hellman of pairing (app/pair.c), so the
 * pairing key never crosses the air. After TweetNaCl's crypto_scalarmult
 * (Bernstein et al., public domain): 16 limbs of 16 bits in 64-bit words,
 * constant time. Its stack (about 2 KB) and code suit the host and the
 * ARM; the RCX pairs at flash time and leaves it out (its cost there:
 * make sizes). */
#ifndef X25519_H
#define X25519_H

#include "qtypes.h"

#define X25519_BYTES 32

/* out = scalar * point (u-coordinates, little-endian; the scalar clamped
 * as RFC 7748 says, the point's top bit ignored). */
void x25519(qu8 out[X25519_BYTES], const qu8 scalar[X25519_BYTES], const qu8 point[X25519_BYTES]);
/* out = scalar * 9, the public key of a secret scalar. */
void x25519_base(qu8 out[X25519_BYTES], const qu8 scalar[X25519_BYTES]);

#endif
