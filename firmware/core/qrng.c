#include "qrng.h"

qu32 qrng_seed(qu32 seed)
{
    return seed ? seed : (qu32)QRNG_ZERO_SEED;
}

qu32 qrng_next(qu32 *state)
{
    qu32 x = *state;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    *state = x;
    return x;
}
