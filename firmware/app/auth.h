/* Authenticated frames: the pairing key, the counters and the trailer
 * (protocol/brickrl.dbc, AuthTrailer; protocol/README.md, "Pairing and
 * signed frames"). A paired brick reads the last AUTH_TRAILER bytes of
 * every frame as counter and tag, and appends them to every frame it
 * sends. The tag is Chaskey-12's (core/mac.h), truncated. */
#ifndef AUTH_H
#define AUTH_H

#include "brickrl_msgs.h"
#include "mac.h"
#include "proto_consts.h"

#define AUTH_TRAILER BRICKRL_MSGS_AUTH_TRAILER_LENGTH /* counter (4), tag (4) */
#define AUTH_TAG PROTO_AUTH_TAG_BYTES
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

/* Four zero bytes: the bind of a frame that answers nothing. */
extern const qu8 auth_unbound[AUTH_TAG];

/* 1 when the len-byte frame at data (its trailer included, len at least
 * AUTH_TRAILER + 1) carries the tag key gives it: the tag over direction
 * (to the brick), id, body and counter (the trailer's first 4 bytes,
 * little-endian, just after the body) and 4 zero bytes of bind. */
int auth_check(const mac_key *key, qu16 id, const qu8 *data, qu16 len);
/* A frame from the host of *len bytes: QC_OK when its trailer holds a tag
 * that matches a's key, the body's length in *len and the counter in
 * *ctr; the protocol's unsigned (*len left as it is) or bad_tag (*len
 * and *ctr set) otherwise. The received tag becomes a->bind either way,
 * so a refusal is bound to what it refuses. Freshness is the caller's
 * (brick_link.c). */
int auth_open(brick_auth *a, qu16 id, const qu8 *data, qu16 *len, qu32 *ctr);
/* Append counter a->tx and the tag (a's key, bound to bind) to the body
 * of len bytes at data; returns the frame's length. */
qu16 auth_seal(const brick_auth *a, qu16 id, qu8 *data, qu16 len, const qu8 *bind);

#endif
