#include <string.h>

#include "auth.h"
#include "msg_bytes.h"
#include "qcore.h"

/* The code below keeps the counter's 4 bytes first and the tag after them. */
typedef char trailer_is_counter_then_tag[(AT(AUTH_TRAILER, COUNTER) == 0 && SIZE(AUTH_TRAILER, COUNTER) == 4 &&
                                          AT(AUTH_TRAILER, TAG) == 4 && SIZE(AUTH_TRAILER, TAG) == AUTH_TAG &&
                                          AUTH_TRAILER == 4 + AUTH_TAG) ? 1 : -1];

const qu8 auth_unbound[AUTH_TAG] = {0, 0, 0, 0};

/* The counter's 4 bytes lie right after the body (the trailer's first
 * field): body and counter go into the MAC in one piece. The tag is the
 * trailer's, just after the counter: written there (sealing, to the
 * host) or compared with what is there (a frame from the host, which is
 * not written to); returns 1 when it matches. */
static int trailer_tag(const mac_key *k, qu8 dir, qu16 id, qu8 *body, qu16 len, const qu8 *bind)
{
    mac_ctx c;
    qu8 buf[MAC_TAG_BYTES];
    qu8 *tag = body + len + 4;
    buf[0] = dir;
    buf[1] = (qu8)id;
    buf[2] = (qu8)(id >> 8);
    mac_begin(&c, k);
    mac_update(&c, buf, 3);
    mac_update(&c, body, (qu16)(len + 4));
    mac_update(&c, bind, AUTH_TAG);
    mac_final(&c, buf);
    if (dir == AUTH_TO_BRICK)
        return mac_equal(buf, tag, AUTH_TAG);
    memcpy(tag, buf, AUTH_TAG);
    return 1;
}

#ifndef BRICK_NO_PAIR /* Pair's check, which a brick without Pair (the RCX) leaves out */
int auth_check(const mac_key *key, qu16 id, const qu8 *data, qu16 len)
{
    return trailer_tag(key, AUTH_TO_BRICK, id, (qu8 *)data, (qu16)(len - AUTH_TRAILER), auth_unbound);
}
#endif

int auth_open(brick_auth *a, qu16 id, const qu8 *data, qu16 *len, qu32 *ctr)
{
    qu16 n = *len;
    if (n < AUTH_TRAILER + 1) { /* a command has its node byte at least */
        memset(a->bind, 0, AUTH_TAG);
        return (int)BRICKRL_MSGS_ACK_STATUS_UNSIGNED_CHOICE;
    }
    n -= AUTH_TRAILER;
    *len = n;
    memcpy(a->bind, data + n + 4, AUTH_TAG);
    *ctr = msg_get(data + n, 4);
    return trailer_tag(&a->key, AUTH_TO_BRICK, id, (qu8 *)data, n, auth_unbound)
               ? QC_OK
               : (int)BRICKRL_MSGS_ACK_STATUS_BAD_TAG_CHOICE;
}

qu16 auth_seal(const brick_auth *a, qu16 id, qu8 *data, qu16 len, const qu8 *bind)
{
    msg_put(data + len, a->tx, 4);
    trailer_tag(&a->key, AUTH_TO_HOST, id, data, len, bind);
    return (qu16)(len + AUTH_TRAILER);
}
