/* Chaskey-12 MAC (Mouha et al., "Chaskey: An Efficient MAC Algorithm for
 * 32-bit Microcontrollers", SAC 2014; Chaskey-12 is the 12-round
 * permutation the authors recommend since 2015): 128-bit key, 128-bit tag
 * that callers truncate. The bytes are those of the reference
 * implementation (key and message words little-endian) on every target,
 * the big-endian H8/300 included. See MAC.md for choice, sizes and cost.
 *
 * Not safe to call from the RCX's IR handler: a tag costs milliseconds
 * (MAC.md); the main loop computes it. */
#ifndef MAC_H
#define MAC_H

#include "qtypes.h"

#define MAC_KEY_BYTES 16
#define MAC_TAG_BYTES 16
#define MAC_ROUNDS 12

/* The key and its two subkeys (K1 = 2K, K2 = 4K in GF(2^128)), worked out
 * once at pairing or boot: the brick does not redo it per frame. */
typedef struct {
    qu8 k[MAC_KEY_BYTES];
    qu8 k1[MAC_KEY_BYTES];
    qu8 k2[MAC_KEY_BYTES];
} mac_key;

/* A message in progress: the state as 16 little-endian bytes, the message
 * bytes XORed straight into it, n of the current block already taken. A
 * full block is permuted only when more bytes follow, since the last block
 * is finished differently (K1 or K2). */
typedef struct {
    qu8 s[16];
    const mac_key *key;
    qu8 n;
} mac_ctx;

void mac_key_setup(mac_key *k, const qu8 key[MAC_KEY_BYTES]);

/* Incremental: begin, update any number of times (the tag is that of the
 * concatenation), final, so a frame's counter, header and payload can be
 * authenticated where they lie. The key must outlive the context; final
 * leaves the context as it was (tag must not overlap it). */
void mac_begin(mac_ctx *c, const mac_key *k);
void mac_update(mac_ctx *c, const qu8 *msg, qu16 len);
void mac_final(const mac_ctx *c, qu8 tag[MAC_TAG_BYTES]);

/* One shot: the same as begin, update, final (not in a build with
 * MAC_NO_ONE_SHOT: the RCX's tonyq, whose frames are signed incrementally). */
void mac_tag(const mac_key *k, const qu8 *msg, qu16 len, qu8 tag[MAC_TAG_BYTES]);

/* 1 when a[0..n) == b[0..n), in a time that depends on n only, so that a
 * forger learns nothing from how long a wrong tag took to refuse. */
int mac_equal(const qu8 *a, const qu8 *b, qu8 n);

#endif
