#include <string.h>

#include "auth.h"
#include "msg_bytes.h"
#include "qcore.h"

typedef char trailer_matches_dbc[(AUTH_TRAILER == LENGTH(AUTH_TRAILER) && AT(AUTH_TRAILER, COUNTER) == 0 &&
                                  AT(AUTH_TRAILER, TAG) == 4 && AUTH_TAG == PROTO_AUTH_TAG_BYTES) ? 1 : -1];

/* The counter's 4 bytes lie right after the body (the trailer's first
 * field): body and counter go into the MAC in one piece. */
void auth_tag(const mac_key *k, qu8 dir, qu16 id, const qu8 *body, qu16 len, const qu8 *bind, qu8 *tag)
{
    mac_ctx c;
    qu8 buf[MAC_TAG_BYTES];
    buf[0] = dir;
    buf[1] = (qu8)id;
    buf[2] = (qu8)(id >> 8);
    mac_begin(&c, k);
    mac_update(&c, buf, 3);
    mac_update(&c, body, (qu16)(len + 4));
    mac_update(&c, bind, AUTH_TAG);
    mac_final(&c, buf);
    memcpy(tag, buf, AUTH_TAG);
}

static const qu8 unbound[AUTH_TAG] = {0, 0, 0, 0};

int auth_open(brick_auth *a, const mac_key *key, qu16 id, const qu8 *data, qu16 len, qu16 *body, qu32 *ctr)
{
    qu8 tag[AUTH_TAG];
    if (len < AUTH_TRAILER + 1) { /* a command has its node byte at least */
        memset(a->bind, 0, AUTH_TAG);
        return (int)BRICKRL_MSGS_ACK_STATUS_UNSIGNED_CHOICE;
    }
    len -= AUTH_TRAILER;
    memcpy(a->bind, data + len + 4, AUTH_TAG);
    *ctr = msg_get(data + len, 4);
    *body = len;
    auth_tag(key, AUTH_TO_BRICK, id, data, len, unbound, tag);
    return mac_equal(tag, a->bind, AUTH_TAG) ? QC_OK : (int)BRICKRL_MSGS_ACK_STATUS_BAD_TAG_CHOICE;
}

qu16 auth_seal(const mac_key *key, qu16 id, qu8 *data, qu16 len, qu32 ctr, const qu8 *bind)
{
    msg_put(data + len, ctr, 4);
    auth_tag(key, AUTH_TO_HOST, id, data, len, bind, data + len + 4);
    return (qu16)(len + AUTH_TRAILER);
}
