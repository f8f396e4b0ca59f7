#include "msg_bytes.h"

void msg_put(qu8 *p, qu32 v, qu8 n)
{
    for (; n; n--, v >>= 8)
        *p++ = (qu8)v;
}

qu32 msg_get(const qu8 *p, qu8 n)
{
    qu32 v = 0;
    while (n--)
        v = (v << 8) | p[n];
    return v;
}
