/* Authenticated frames: the pairing key, the counters and the trailer
 * (protocol/brickrl.dbc, AuthTrailer; protocol/README.md, "Pairing and
 * signed frames"). A paired brick reads the last AUTH_TRAILER bytes of
 * every frame as counter and tag, and appends them to every frame it
 * sends. The tag is Chaskey-12's (core/mac.h), truncated. */
#ifndef AUTH_H
#define AUTH_H

#include "mac.h"
#include "proto_consts.h"

#define AUTH_TRAILER 8 /* counter (4), tag (4): AuthTrailer's length, checked at build */
#define AUTH_TAG 4
#define AUTH_TO_BRICK 0 /* the direction byte the tag covers */
#define AUTH_TO_HOST 1

typedef struct {
    mac_key key;
    qu32 rx;       /* the highest host counter accepted */
    qu32 tx;       /* the last counter this brick used */
    qu32 rx_floor; /* kept in the store: above every counter accepted ... */
    qu32 tx_floor; /* ... and used, so a restart never goes back */
    qu8 paired;
    qu8 bind[AUTH_TAG]; /* the tag of the host frame being answered (0: unasked) */
} brick_auth;

/* The tag over direction, id, body, counter and bind (AUTH_TAG bytes);
 * the counter's 4 bytes (little-endian) are those just after the body of
 * len bytes, where the trailer has them. */
void auth_tag(const mac_key *k, qu8 dir, qu16 id, const qu8 *body, qu16 len, const qu8 *bind, qu8 *tag);
/* A frame from the host: QC_OK when its trailer holds a tag that matches
 * (key is the one to check with), the body's length in *body and the
 * counter in *ctr; the protocol's unsigned or bad_tag otherwise. The
 * received tag becomes a->bind either way, so a refusal is bound to what
 * it refuses. Freshness is the caller's (brick_link.c). */
int auth_open(brick_auth *a, const mac_key *key, qu16 id, const qu8 *data, qu16 len, qu16 *body, qu32 *ctr);
/* Append counter ctr and the tag to the body of len bytes at data. */
qu16 auth_seal(const mac_key *key, qu16 id, qu8 *data, qu16 len, qu32 ctr, const qu8 *bind);

#endif
