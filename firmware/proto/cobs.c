#include "cobs.h"

/* Pointers rather than indices: on the H8/300 each indexed access costs a
 * zero extension and an add. */
qu8 cobs_encode(const qu8 *in, qu8 n, qu8 *out, qu8 avoid)
{
    qu8 *code_at = out, *o = out + 1, code = 1, b;
    if (n > COBS_MAX_IN)
        return 0;
    for (; n; n--) {
        b = *in++; /* read before o, never ahead of in, writes its place */
        if (b == 0) {
            *code_at = code;
            code_at = o++;
            code = 1;
        } else {
            *o++ = b;
            code++;
        }
    }
    *code_at = code;
    n = (qu8)(o - out);
    while (o > out) /* the plain code, then `avoid` kept out of it */
        *--o ^= avoid;
    return n;
}

int cobs_decode(const qu8 *in, qu8 n, qu8 *out, qu8 avoid)
{
    const qu8 *end = in + n;
    qu8 *o = out, code, k, b;
    while (in < end) {
        code = (qu8)(*in++ ^ avoid);
        if (code == 0 || code - 1 > end - in)
            return -1;
        for (k = code; --k;) {
            b = (qu8)(*in++ ^ avoid);
            if (b == 0)
                return -1;
            *o++ = b;
        }
        if (code != 0xFF && in < end)
            *o++ = 0;
    }
    return (int)(o - out);
}
