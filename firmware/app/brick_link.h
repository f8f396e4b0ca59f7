/* The brick's end of the host protocol (protocol/brickrl.dbc): commands in,
 * acks, telemetry and table transfers out. Transport-free: the port feeds
 * it frames and sends the frames it hands back; time is the HAL's clock. */
#ifndef BRICK_LINK_H
#define BRICK_LINK_H

#include "auth.h"
#include "chunks.h"
#include "isotp.h"
#include "proto_consts.h"
#include "tony_app.h"

/* The transmit side has two parts (brick_tx takes from them in this order):
 * - replies (Ack, Pong, Error and every ISO-TP frame, flow control
 *   included): a ring of BRICK_TXQ frames, sent first, never held, never
 *   pushed out by telemetry. A reply that finds the ring full is lost (the
 *   host retries its command; a lost flow control times the upload out and
 *   the host sends it again); a dump's own data frames keep BRICK_TX_SPARE
 *   slots free for those and wait in ISO-TP until there is room.
 * - unsolicited frames (Telemetry, Status, Sensors): one slot of each kind,
 *   the newest replacing the one not yet sent, so a slow or busy link drops
 *   the oldest telemetry and never a reply. They go only when no reply is
 *   waiting, no table transfer is going out, and HostWindowMs (DBC) have
 *   passed since the last frame from the host and since the brick's last
 *   reply went out (brick_tx asked again after a reply: the port's
 *   transmitter is free), which leaves the host the line for the next
 *   frame of its exchange. */
#ifndef BRICK_TXQ
#define BRICK_TXQ 6 /* the RCX build: 2 (its sender takes one frame at a time) */
#endif
#ifndef BRICK_TX_SPARE
#define BRICK_TX_SPARE 2 /* the RCX build: 1 of its 2 */
#endif
#define BRICK_UNSOL 3 /* Telemetry, Status, Sensors: consecutive ids in the DBC */
#define BRICK_UNSOL_MAX 8
#define BRICK_XFER_HEAD 10 /* TableHeader's length in the DBC (checked at build) */

#ifdef BRICK_NO_ISOTP
/* A brick without CAN (the RCX, built with BRICK_NO_ISOTP): chunked
 * transfers only, so no ISO-TP code, and one buffer for an upload or a
 * dump (a brick runs one at a time: a dump asked for during an upload is
 * busy, an upload ends a dump), which leaves 668 bytes of RAM to the
 * pairing. The fields are named as isotp_link's, so one brick_link.c
 * serves both builds. */
typedef struct {
    qu8 frame_len, pad;
    qu8 buf[ISOTP_MAX];
} brick_bufs;
#define BRICK_RX_BUF(b) ((b)->tp.buf)
#define BRICK_TX_BUF(b) ((b)->tp.buf)
#else
typedef isotp_link brick_bufs;
#define BRICK_RX_BUF(b) ((b)->tp.rx_buf)
#define BRICK_TX_BUF(b) ((b)->tp.tx_buf)
#endif

typedef struct {
    tony_app *app;
    qu8 node;
    qu8 running;
    qu8 errors;
    qu8 store_ok;
    /* Telemetry every tele_every steps (0: none); brick_init sets the DBC's
     * TelemetryEverySteps, a port may change it after (the emulator's
     * --telemetry-every). Counted down, as the H8/300 has no cheap divide. */
    qu8 tele_every;
    qu8 tele_in;    /* steps to the next Telemetry */
    qu8 sensors_in; /* steps to the next Sensors */
    qu8 unsol;      /* bit k: unsol_data[k] holds a frame to send */
    qu8 hush;       /* 1 while within HostWindowMs of the host's last frame (or our reply) */
    qu8 replied;    /* the last frame brick_tx gave was a reply */
    qu16 hush_end;  /* 16-bit ms, as the ISO-TP deadlines; hush clears it in time */
    qu16 next_status; /* 16-bit ms: the period is far below the 32 s wrap */
    qu8 unsol_data[BRICK_UNSOL][BRICK_UNSOL_MAX];
    brick_bufs tp;
    /* Chunked transfers (byte links): the data in tp's buffers, up into
     * rx_buf, down from tx_buf; up_status is the finished upload's answer,
     * given again to every XferCheck of its seq (0xFF: not finished). */
    chunks up, down;
    qu8 up_status;
    qu8 down_again;  /* rounds of the dump's last request to send, counting the one going out (0 or 1: no more) */
    qu8 down_first;  /* that request: first, bits (first 0xFF: every chunk) */
    qu32 down_bits;
    qu8 xfer_idle;   /* Status periods since the last transfer frame: at XferIdleMs both transfers end */
    /* Node ids other bricks were heard on (their Status or Pong), bit n of
     * byte n / 8: [0] since the last Status went out, [1] the period
     * before, so SetNode can refuse an id that answers on the bus. */
    qu8 heard[2][(PROTO_MAX_NODE + 8) / 8];
    /* The pairing: key and counters (auth.h). Paired, the brick takes
     * only frames signed with the key, each with a counter above the last
     * it took (a Ping's is a nonce: Ping changes nothing), and signs
     * everything it sends. pair_open: a hand is on the brick (the port
     * sets it: the emulator's --pair-open; the RCX takes no Pair), so Pair may set a key. */
    brick_auth auth;
    qu8 pair_open;
#ifndef BRICK_NO_PAIR
    /* Pairing over the air (link_pair.c): the port gives the entropy (no
     * PRNG of the core's is fit to make a secret) and shows the code; with
     * no entropy the brick refuses Pair (pair_closed). */
    void (*entropy)(qu8 *out, qu16 n);
    void (*show_code)(qu32 code); /* 0..999999, or PAIR_CODE_NONE: the code is gone */
    struct {
        qu8 stage; /* PAIR_* in link_pair.c */
        qu8 fails; /* confirms with a bad tag since the hand went on */
        qu8 seq;   /* the Pair code that drew this code */
        qu32 code;
        qu8 secret[32]; /* the brick's X25519 scalar for this code */
        qu8 heard[32];  /* the host's masked key, as it came (a repeat is answered alike) */
        qu8 said[32];   /* the brick's masked key, as it went */
        qu8 key[16];    /* the key both derive, taken on a good confirm */
    } pairing;
#endif
#ifndef BRICK_AIR_BOUNDS_GUESSES
    qu8 tag_hold;      /* 1: a tag failed, and no tag is checked before tag_hold_end */
    qu16 tag_hold_end; /* 16-bit ms: AuthHoldoffMs is far below the wrap */
    qu32 tags_checked; /* every tag of a frame checked (the emulator's stats: the guess rate) */
#endif
    qu32 up_floor;           /* the host counter before the upload's XferBegin */
    proto_frame txq[BRICK_TXQ];
    qu8 tx_head, tx_count;
} brick_link;

/* frame_len 8 (classic CAN) or 64; pad: pad long frames to CAN FD sizes. */
void brick_init(brick_link *b, tony_app *app, qu8 node, qu8 frame_len, qu8 pad);
/* A frame from the transport. */
void brick_rx(brick_link *b, const proto_frame *f);
/* Pair with key (16 bytes): the key built into the program, or the one a
 * Pair brought. The same key again changes nothing; counters never go back. */
void brick_pair(brick_link *b, const qu8 *key);
#ifndef BRICK_NO_PAIR
#define PAIR_CODE_NONE 0xFFFFFFFFul
/* The port's hand on the brick: 1 opens pairing (the fails counted anew),
 * 0 closes it and forgets any code and secret. */
void brick_pair_open(brick_link *b, qu8 open);
#endif
/* Timers (ISO-TP, heartbeat) and, when running and due, one control step. */
void brick_poll(brick_link *b);
/* A Control op (BRICKRL_MSGS_CONTROL_OP_*) from the brick itself, its
 * buttons say; returns the status the host would have been sent. */
int brick_control(brick_link *b, qu8 op, qu8 seq);
/* The next frame to send, replies first; 0 when there is none (or only
 * unsolicited frames, held while the host may still be speaking). A port
 * calls it when its transmitter is free: what it takes is sent now. */
int brick_tx(brick_link *b, proto_frame *out);

#endif
