/* Pairing over the air (brickrl.dbc, Pair and PairReply; protocol/README.md,
 * "Pairing"): an X25519 exchange whose public keys are masked with the code
 * the brick shows, so only who read the brick's display can take part, and
 * the key, derived on both sides, never crosses the air. One exchange per
 * code: a passive listener learns a bit or so of a code from the masked
 * keys (a wrong code unmasks to a point on the curve half the time), an
 * attacker in the middle must guess the code it never saw, once per code,
 * PairTries codes per hand on the brick. One part of brick_link.c (through
 * link_dispatch.c), which includes it. */
#ifndef BRICK_LINK_UNIT
#error "link_pair.c is part of brick_link.c: compile that"
#endif
#include "sha256.h"
#include "x25519.h"

#define PAIR_NONE 0   /* no code shown */
#define PAIR_CODE 1   /* a code shown, no key heard */
#define PAIR_KEYED 2  /* keys exchanged, the confirm awaited */
#define PAIR_TAKEN 3  /* confirmed: a repeat of the confirm is answered again */
#define PAIR_KEY_AT LENGTH(PAIR)
#define PAIR_KEY_LEN (LENGTH(PAIR) + X25519_BYTES + 8) /* padded to the CAN FD length 48 */
#define PAIR_OP(name) BRICKRL_MSGS_PAIR_OP_##name##_CHOICE

typedef char pair_key_frame_is_fd[(PAIR_KEY_LEN == 48 && LENGTH(PAIR_REPLY) == LENGTH(PAIR)) ? 1 : -1];

static void pair_label(sha256_ctx *c, const char *label)
{
    sha256_begin(c);
    sha256_update(c, (const qu8 *)label, (qu16)strlen(label));
}

static void pair_code_bytes(qu8 *out, qu32 code)
{
    msg_put(out, code, 4); /* little-endian, as every field */
}

/* The mask of a direction's key (0 host's, 1 brick's) under the code. */
static void pair_mask(qu8 *key, qu8 dir, qu32 code)
{
    sha256_ctx c;
    qu8 m[SHA256_BYTES], i;
    pair_label(&c, "brickrl pair mask");
    m[0] = dir;
    pair_code_bytes(m + 1, code);
    sha256_update(&c, m, 5);
    sha256_final(&c, m);
    for (i = 0; i < X25519_BYTES; i++)
        key[i] ^= m[i];
}

static void pair_show(brick_link *b, qu32 code)
{
    if (b->show_code)
        b->show_code(code);
}

/* A new code and secret, shown; the exchange before them is void. */
static void pair_new_code(brick_link *b)
{
    qu8 r[4];
    qu32 v;
    do { /* uniform over the codes: draws in the last partial range are redrawn */
        b->entropy(r, 4);
        v = msg_get(r, 4);
    } while (v >= 0xFFFFFFFFul - 0xFFFFFFFFul % PROTO_PAIR_CODES);
    b->entropy(b->pairing.secret, X25519_BYTES);
    b->pairing.code = v % PROTO_PAIR_CODES;
    b->pairing.stage = PAIR_CODE;
    pair_show(b, b->pairing.code);
}

void brick_pair_open(brick_link *b, qu8 open)
{
    b->pair_open = open;
    b->pairing.fails = 0;
    if (!open && b->pairing.stage != PAIR_NONE) {
        memset(&b->pairing, 0, sizeof b->pairing);
        pair_show(b, PAIR_CODE_NONE);
    }
}

/* The brick's public key masked into said, the key derived from the host's
 * masked one in heard; 0 when the host's key is one of the few whose
 * shared secret is 0 (RFC 7748: refuse it). */
static int pair_exchange(brick_link *b)
{
    qu8 host[X25519_BYTES], mine[X25519_BYTES], shared[X25519_BYTES], out[SHA256_BYTES], code[4], top, any = 0, i;
    sha256_ctx c;
    memcpy(host, b->pairing.heard, X25519_BYTES);
    pair_mask(host, 0, b->pairing.code);
    host[31] &= 0x7F; /* the top bit was random: X25519 ignores it */
    x25519_base(mine, b->pairing.secret);
    x25519(shared, b->pairing.secret, host);
    for (i = 0; i < X25519_BYTES; i++)
        any |= shared[i];
    if (!any)
        return 0;
    pair_label(&c, "brickrl pair key");
    sha256_update(&c, shared, X25519_BYTES);
    sha256_update(&c, host, X25519_BYTES);
    sha256_update(&c, mine, X25519_BYTES);
    pair_code_bytes(code, b->pairing.code);
    sha256_update(&c, code, 4);
    sha256_final(&c, out);
    memcpy(b->pairing.key, out, MAC_KEY_BYTES);
    b->entropy(&top, 1);
    mine[31] |= (qu8)(top & 0x80); /* a random top bit: a masked key tells nothing by it */
    pair_mask(mine, 1, b->pairing.code);
    memcpy(b->pairing.said, mine, X25519_BYTES);
    memset(shared, 0, sizeof shared);
    return 1;
}

/* PairReply op, with the brick's masked key after it for op key. Never
 * signed: nothing is agreed yet. */
static void pair_reply(brick_link *b, qu8 seq, qu8 op)
{
    proto_frame *f = reply(b, 0, seq);
    qu8 len = LENGTH(PAIR_REPLY);
    if (!f)
        return;
    f->data[AT(PAIR_REPLY, OP)] = op;
    if (op == PAIR_OP(KEY)) {
        memcpy(f->data + len, b->pairing.said, X25519_BYTES);
        len = PAIR_KEY_LEN;
    }
    push(b, f, FRAME_ID(PAIR_REPLY), len, 0);
}

/* Pair: QC_OK with the reply sent (code, key) or the key taken (confirm:
 * the caller acks, signed with it), or the refusal to ack. */
static int pair(brick_link *b, const proto_frame *f, qu8 *replied)
{
    const qu8 *d = f->data;
    qu8 op = f->len > AT(PAIR, OP) ? d[AT(PAIR, OP)] : 0xFF;
    mac_key k;
    *replied = 0;
    if (!b->pair_open || !b->entropy || FRAME_MAX(b) < PAIR_KEY_LEN)
        return ST(PAIR_CLOSED);
    if (op == PAIR_OP(CODE) && f->len == LENGTH(PAIR)) {
        /* a copy of the one answered (the host sends copies on a bad
         * link): the same code, answered again; anything else, a new one */
        if (b->pairing.stage != PAIR_CODE || d[1] != b->pairing.seq)
            pair_new_code(b);
        b->pairing.seq = d[1];
        pair_reply(b, d[1], op);
        *replied = 1;
        return QC_OK;
    }
    if (op == PAIR_OP(KEY) && f->len == PAIR_KEY_LEN) {
        if (b->pairing.stage == PAIR_KEYED && !memcmp(b->pairing.heard, d + PAIR_KEY_AT, X25519_BYTES)) {
            pair_reply(b, d[1], op); /* the same key again: its answer was lost */
            *replied = 1;
            return QC_OK;
        }
        if (b->pairing.stage != PAIR_CODE) {
            if (b->pairing.stage != PAIR_NONE)
                pair_new_code(b); /* one exchange per code */
            return ST(STALE);
        }
        memcpy(b->pairing.heard, d + PAIR_KEY_AT, X25519_BYTES);
        if (!pair_exchange(b)) {
            pair_new_code(b);
            return ST(BAD_PARAM);
        }
        b->pairing.stage = PAIR_KEYED;
        pair_reply(b, d[1], op);
        *replied = 1;
        return QC_OK;
    }
    if (op == PAIR_OP(CONFIRM) && f->len == LENGTH(PAIR) + AUTH_TRAILER) {
        if (b->pairing.stage != PAIR_KEYED && b->pairing.stage != PAIR_TAKEN)
            return ST(STALE);
        mac_key_setup(&k, b->pairing.key);
        if (!auth_check(&k, f->id, f->data, f->len)) { /* command() made its tag the bind */
            if (b->pairing.stage == PAIR_TAKEN)
                return ST(BAD_TAG);
            if (++b->pairing.fails >= PROTO_PAIR_TRIES) {
                brick_pair_open(b, 0); /* closed until a hand is on the brick again */
                return ST(PAIR_CLOSED);
            }
            pair_new_code(b);
            return ST(BAD_TAG);
        }
        memset(b->pairing.secret, 0, sizeof b->pairing.secret);
        b->pairing.stage = PAIR_TAKEN;
        brick_pair(b, b->pairing.key);
        pair_show(b, PAIR_CODE_NONE);
        return QC_OK;
    }
    return op > PAIR_OP(CONFIRM) ? ST(BAD_OP) : ST(BAD_LENGTH);
}
