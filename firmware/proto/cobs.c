#include "cobs.h"

qu8 cobs_encode(const qu8 *in, qu8 n, qu8 *out, qu8 avoid)
{
    qu8 code_at = 0, code = 1, o = 1, i;
    if (n > COBS_MAX_IN)
        return 0;
    for (i = 0; i < n; i++) {
        if (in[i] == 0) {
            out[code_at] = (qu8)(code ^ avoid);
            code_at = o++;
            code = 1;
        } else {
            out[o++] = (qu8)(in[i] ^ avoid);
            code++;
        }
    }
    out[code_at] = (qu8)(code ^ avoid);
    return o;
}

int cobs_decode(const qu8 *in, qu8 n, qu8 *out, qu8 avoid)
{
    qu8 i = 0, o = 0, code, k;
    while (i < n) {
        code = (qu8)(in[i++] ^ avoid);
        if (code == 0 || code - 1 > n - i)
            return -1;
        for (k = 1; k < code; k++) {
            qu8 b = (qu8)(in[i++] ^ avoid);
            if (b == 0)
                return -1;
            out[o++] = b;
        }
        if (code != 0xFF && i < n)
            out[o++] = 0;
    }
    return o;
}
