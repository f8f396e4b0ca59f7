/* The core's PRNG: Marsaglia xorshift32 (shifts 13, 17, 5).
 * Written out in SPEC.md so the Python mirror can reproduce the stream. */
#ifndef QRNG_H
#define QRNG_H

#include "qtypes.h"

/* xorshift32 has the fixed point 0; seed 0 is replaced by this constant. */
#define QRNG_ZERO_SEED 0x6D2B79F5UL

qu32 qrng_seed(qu32 seed);
qu32 qrng_next(qu32 *state);

#endif
