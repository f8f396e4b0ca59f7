#include <string.h>
#include <stddef.h> /* after string.h: brickOS's mem.h defines NULL unguarded */

#include "brick_link.h"
#include "crc16.h"
#include "hal.h"
#include "msg_bytes.h"
#include "proto_consts.h"
#include "store.h"

/* The largest transfer: the seeker's table, signed; the current task's may be less. */
#define XFER_SIZE (BRICK_XFER_HEAD + TONY_APP_CELLS + 2 + AUTH_TRAILER)
#define ST(name) ((int)BRICKRL_MSGS_ACK_STATUS_##name##_CHOICE)

typedef char xfer_head_matches_dbc[(BRICK_XFER_HEAD == LENGTH(TABLE_HEADER)) ? 1 : -1];
typedef char a_dump_leaves_room_for_replies[(BRICK_TX_SPARE >= 1 && BRICK_TX_SPARE < BRICK_TXQ) ? 1 : -1];
typedef char xfer_fits_isotp[(XFER_SIZE <= ISOTP_MAX) ? 1 : -1];
/* The DBC's MaxTableCells names the largest table a brick holds: this one's. */
typedef char largest_table_is_the_dbcs[(TONY_APP_CELLS == PROTO_MAX_TABLE_CELLS || !TONY_APP_HAS_SEEK) ? 1 : -1];

/* Every signal of these is written or read below. */
MESSAGE_HAS(ACK, 5);
MESSAGE_HAS(ERROR, 3);
MESSAGE_HAS(PING, 3);
MESSAGE_HAS(PONG, 11);
MESSAGE_HAS(CONTROL, 3);
MESSAGE_HAS(SET_PARAMS, 8);
MESSAGE_HAS(SET_SEED, 3);
MESSAGE_HAS(SET_NODE, 3);
MESSAGE_HAS(TELEMETRY, 6);
MESSAGE_HAS(SENSORS, 7);
MESSAGE_HAS(STATUS, 6);
MESSAGE_HAS(TABLE_HEADER, 7);
MESSAGE_HAS(XFER_BEGIN, 6);
MESSAGE_HAS(UP_CHUNK, 3);
MESSAGE_HAS(XFER_CHECK, 2);
MESSAGE_HAS(XFER_RESEND, 5);
MESSAGE_HAS(XFER_STATE, 4);
MESSAGE_HAS(DOWN_CHUNK, 3);
MESSAGE_HAS(PAIR, 2);
/* A chunk frame is its header, then the chunk's bytes. */
typedef char chunk_heads_match[(LENGTH(UP_CHUNK) == LENGTH(DOWN_CHUNK) && AT(UP_CHUNK, INDEX) == AT(DOWN_CHUNK, INDEX)) ? 1 : -1];
#define CHUNK_HEAD LENGTH(UP_CHUNK)
/* A signed frame is its body and the trailer, at most FRAME_MAX_DATA: the
 * body of a frame_len link's frame is what is left. */
#define BODY_MAX(b) ((qu8)((b)->tp.frame_len < FRAME_MAX_DATA - AUTH_TRAILER ? (b)->tp.frame_len \
                                                                        : FRAME_MAX_DATA - AUTH_TRAILER))
#define FRAME_MAX(b) ((qu8)((b)->tp.frame_len < FRAME_MAX_DATA ? (b)->tp.frame_len : FRAME_MAX_DATA))
#define UP_DONE_NOT 0xFF
/* Commands carry node and seq in bytes 0 and 1, which for_me and command
 * read before they know which command it is. */
#define NODE_SEQ_FIRST(M) (AT(M, NODE) == 0 && AT(M, SEQ) == 1)
typedef char commands_start_with_node_and_seq[(NODE_SEQ_FIRST(PING) && NODE_SEQ_FIRST(CONTROL) &&
                                               NODE_SEQ_FIRST(SET_PARAMS) && NODE_SEQ_FIRST(SET_SEED) &&
                                               NODE_SEQ_FIRST(SET_NODE)) ? 1 : -1];
#define NODE_SEQ_BYTES(M) (BYTE_WIDE(M, NODE) + BYTE_WIDE(M, SEQ))
typedef char commands_node_and_seq_are_bytes[1 + NODE_SEQ_BYTES(PING) + NODE_SEQ_BYTES(CONTROL) +
                                             NODE_SEQ_BYTES(SET_PARAMS) + NODE_SEQ_BYTES(SET_SEED) +
                                             NODE_SEQ_BYTES(SET_NODE)];

/* Pong's paired flag is a bit of the same byte. */
typedef char paired_beside_mode[(AT(PONG, PAIRED) == AT(PONG, RUNNING)) ? 1 : -1];

/* running and mode share a byte in Pong and Status, in the same places;
 * a dump's header flags carry them alike (bit 0 running, bit 1 greedy). */
#define SAME_BITS(S) (BRICKRL_MSGS_PONG_##S##_SHIFT == BRICKRL_MSGS_STATUS_##S##_SHIFT)
typedef char mode_shares_running_byte[(AT(PONG, MODE) == AT(PONG, RUNNING) && AT(STATUS, MODE) == AT(STATUS, RUNNING) &&
                                       SAME_BITS(RUNNING) && SAME_BITS(MODE) &&
                                       BRICKRL_MSGS_STATUS_RUNNING_SHIFT == 0 && BRICKRL_MSGS_STATUS_MODE_SHIFT == 1) ? 1 : -1];

/* A wide signal from a 32-bit variable: PUT, with the value read in one place. */
static void put_from(qu8 *p, const qu32 *v, qu8 n)
{
    msg_put(p, *v, n);
}
#define PUT_AT(buf, M, S, v) put_from((buf) + AT(M, S), (v), SIZE(M, S))

static qu8 mode_byte(const brick_link *b)
{
    return (qu8)(BITS(STATUS, RUNNING, b->running) | BITS(STATUS, MODE, b->app->greedy));
}

/* The current task's table: n_states x n_actions of the core. */
static inline qu16 cells(const brick_link *b) __attribute__((always_inline));
static inline qu16 cells(const brick_link *b)
{
    return (qu16)((qu16)b->app->core.n_states * b->app->core.n_actions);
}

/* Unsolicited frames: one slot per kind, slot k for frame id Telemetry + k. */
#define UN_TELEMETRY 0
#define UN_STATUS 1
#define UN_SENSORS 2
typedef char unsolicited_ids_follow[(FRAME_ID(STATUS) == FRAME_ID(TELEMETRY) + UN_STATUS &&
                                     FRAME_ID(SENSORS) == FRAME_ID(TELEMETRY) + UN_SENSORS &&
                                     LENGTH(TELEMETRY) <= BRICK_UNSOL_MAX && LENGTH(STATUS) <= BRICK_UNSOL_MAX &&
                                     LENGTH(SENSORS) <= BRICK_UNSOL_MAX) ? 1 : -1];
static const qu8 unsol_len[BRICK_UNSOL] = {LENGTH(TELEMETRY), LENGTH(STATUS), LENGTH(SENSORS)};
/* The deadlines live on the 16-bit clock (ISO-TP's, MS16_*): under 32 s. */
typedef char periods_fit_16_bits[(PROTO_HOST_WINDOW_MS < 32768 && PROTO_STATUS_PERIOD_MS < 32768) ? 1 : -1];

static void keep_auth(brick_link *b)
{
    store_keep_auth(b->app, b->node, &b->auth);
}

/* Each counter's floor lies two counters after it (rx, tx, rx_floor, tx_floor). */
typedef char floors_follow_counters[(offsetof(brick_auth, rx_floor) == offsetof(brick_auth, rx) + 2 * sizeof(qu32) &&
                                     offsetof(brick_auth, tx_floor) == offsetof(brick_auth, tx) + 2 * sizeof(qu32)) ? 1 : -1];

/* Counter *c (rx or tx) just moved on: its floor moved on and kept
 * (before the counter is used) when the counter reached it. */
static void counted(brick_link *b, qu32 *c)
{
    if (*c >= c[2]) {
        c[2] = *c + PROTO_COUNTER_FLOOR_STEP;
        keep_auth(b);
    }
}

/* The body of len bytes at data signed in place (paired only) with the
 * next counter, bound to bind; returns the frame's length. */
static qu16 seal(brick_link *b, qu16 id, qu8 *data, qu16 len, const qu8 *bind)
{
    brick_auth *a = &b->auth;
    if (!a->paired)
        return len;
    a->tx++;
    counted(b, &a->tx);
    return auth_seal(a, id, data, len, bind);
}

/* A host counter above the last one taken: taken (replays, stale frames
 * and counters about to wrap refused). */
static int fresh(brick_link *b, qu32 ctr)
{
    if (ctr <= b->auth.rx || ctr > 0xFFFFFFFFul - PROTO_COUNTER_FLOOR_STEP)
        return ST(STALE);
    b->auth.rx = ctr;
    counted(b, &b->auth.rx);
    return QC_OK;
}

/* A reply into the ring, after the replies already there; reserve: slots
 * it must leave free. 0 when it does not fit (it is dropped). bind: the
 * tag of the request it answers, signed with it; 0: not signed (ISO-TP's
 * own frames, whose transfer is signed whole). */
static proto_frame *ring(brick_link *b, qu8 i)
{
    return &b->txq[i]; /* the one multiply (the H8/300's 8-bit one) */
}

/* The ring's next free slot, with reserve slots left after it; 0: full. */
static proto_frame *tail(brick_link *b, qu8 reserve)
{
    qu8 i;
    if (b->tx_count + reserve >= BRICK_TXQ)
        return 0;
    i = (qu8)(b->tx_head + b->tx_count);
    if (i >= BRICK_TXQ)
        i -= BRICK_TXQ; /* no divide on the H8/300 */
    return ring(b, i);
}

/* The frame written into tail's slot: queued, len bytes, signed if bind. */
static void push(brick_link *b, proto_frame *f, qu16 id, qu8 len, const qu8 *bind)
{
    f->id = id;
    f->len = bind ? (qu8)seal(b, id, f->data, len, bind) : len;
    b->tx_count++;
}

/* The brick's own replies are written straight into the ring's next
 * free slot (reserve slots left after it), which reply gives with the
 * node and seq in place (every reply but Error, which writes its code
 * over the seq, has them first); 0: the ring is full and the reply lost. */
#define NODE_SEQ_AT(M) (AT(M, NODE) == 0 && AT(M, SEQ) == 1 && BYTE_WIDE(M, NODE) + BYTE_WIDE(M, SEQ) == 0)
typedef char replies_start_with_node_and_seq[(NODE_SEQ_AT(ACK) && NODE_SEQ_AT(PONG) && NODE_SEQ_AT(XFER_STATE) &&
                                              NODE_SEQ_AT(DOWN_CHUNK) && AT(ERROR, NODE) == 0) ? 1 : -1];

/* A reply pushed, signed and bound to the request it answers. */
static void answer(brick_link *b, proto_frame *f, qu16 id, qu8 len)
{
    push(b, f, id, len, b->auth.bind);
}

static proto_frame *reply(brick_link *b, qu8 reserve, qu8 seq)
{
    proto_frame *f = tail(b, reserve);
    if (f) {
        f->data[0] = b->node;
        f->data[1] = seq;
    }
    return f;
}

#ifdef BRICK_NO_ISOTP
#define TX_BUSY(b) 0
#define PADDED(b) 0 /* no CAN FD bus (no ISO-TP) to keep: a byte link (ISOTP_NO_PAD) */
#else
#define PADDED(b) ((b)->tp.pad)
#define TX_BUSY(b) isotp_tx_busy(&(b)->tp)
static int enqueue(brick_link *b, qu16 id, const qu8 *data, qu8 len, qu8 reserve, const qu8 *bind)
{
    proto_frame *f = tail(b, reserve);
    if (!f)
        return 0;
    memcpy(f->data, data, len);
    push(b, f, id, len, bind);
    return 1;
}
/* A transfer's data frames (single, first, consecutive) leave room for
 * acks and flow control; ISO-TP sends a refused one again on its next
 * poll. Flow control frames take any slot. */
static int isotp_out(void *ctx, const proto_frame *f)
{
    return enqueue((brick_link *)ctx, f->id, f->data, f->len,
                   (qu8)((f->data[0] & 0xF0) == 0x30 ? 0 : BRICK_TX_SPARE), 0);
}
#endif

static void pump_chunks(brick_link *b);

/* Node n's bit in a heard map: bit n & 7 of byte n / 8. */
static inline qu8 node_bit(qu8 n) __attribute__((always_inline));
static inline qu8 node_bit(qu8 n)
{
    return (qu8)(1u << (n & 7));
}

/* Another brick was heard on node n lately. */
static int heard(const brick_link *b, qu8 n)
{
    return ((b->heard[0][n >> 3] | b->heard[1][n >> 3]) & node_bit(n)) != 0;
}

/* Other bricks' Status heartbeats and Pongs: which ids answer on the bus. */
static void overhear(brick_link *b, const proto_frame *f)
{
    qu8 n = f->data[0];
    if ((f->id == FRAME_ID(STATUS) || f->id == FRAME_ID(PONG)) && f->len >= 1 && n <= PROTO_MAX_NODE)
        b->heard[0][n >> 3] |= node_bit(n);
}

/* An unsolicited frame of kind k is written straight into its slot,
 * replacing the one of its kind not yet sent, and marked to go. */
#define HOLD(b, k) ((b)->unsol |= (qu8)(1u << (k)))

/* Within HostWindowMs of the host's last frame; the flag, cleared once the
 * window is seen over, keeps the 16-bit deadline from wrapping round. */
static qu8 hushed(brick_link *b)
{
    if (b->hush && MS16_REACHED(hal_now_ms(), b->hush_end))
        b->hush = 0;
    return b->hush;
}

/* The host's turn: for HostWindowMs the brick sends only replies. */
static inline void host_turn(brick_link *b) __attribute__((always_inline));
static inline void host_turn(brick_link *b)
{
    b->hush = 1;
    b->hush_end = (qu16)(hal_now_ms() + PROTO_HOST_WINDOW_MS);
}

int brick_tx(brick_link *b, proto_frame *out)
{
    qu8 k = 0, m = 1;
    pump_chunks(b);
    if (b->tx_count) {
        memcpy(out, ring(b, b->tx_head), sizeof *out);
        if (++b->tx_head == BRICK_TXQ)
            b->tx_head = 0;
        b->tx_count--;
#ifndef BRICK_NO_ISOTP /* the only Error frames are ISO-TP's and the store's (ISO-TP builds) */
        if (out->id != FRAME_ID(ERROR))
#endif
            b->replied = 1; /* an answer the host waits for (an Error is not) */
        return 1;
    }
    /* Asked again after a reply: the port's transmitter is free, so the
     * reply is out and the host, who was waiting for it, may speak next. */
    if (b->replied) {
        b->replied = 0;
        host_turn(b);
    }
    /* a transfer going out is owed to the host whole: its frames first */
    if (!b->unsol || hushed(b) || TX_BUSY(b))
        return 0;
    for (; !(b->unsol & m); m = (qu8)(m << 1))
        k++;
    b->unsol ^= m; /* that bit was set */
    out->id = (qu16)(FRAME_ID(TELEMETRY) + k);
    memcpy(out->data, b->unsol_data[k], unsol_len[k]);
    out->len = (qu8)seal(b, out->id, out->data, unsol_len[k], auth_unbound);
    return 1;
}

/* The command an Ack answers, its seq and cmd in one argument (the H8/300
 * passes three in registers); status and detail likewise. */
#define SEQ_CMD(seq, cmd) ((qu16)((qu8)(seq) | ((qu16)(qu8)(cmd) << 8)))
#define DETAIL(d) ((qu16)(d) << 8)

static void ack(brick_link *b, qu16 seq_cmd, qu16 status_detail)
{
    proto_frame *f = reply(b, 0, (qu8)seq_cmd);
    qu8 status = (qu8)status_detail;
    if (status)
        b->errors++;
    if (!f)
        return;
    PUT(f->data, ACK, CMD, (qu8)(seq_cmd >> 8));
    PUT(f->data, ACK, STATUS, status);
    PUT(f->data, ACK, DETAIL, (qu8)(status_detail >> 8));
    answer(b, f, FRAME_ID(ACK), LENGTH(ACK));
}

#ifndef BRICK_NO_ISOTP
static void error(brick_link *b, qu8 code, qu8 detail)
{
    proto_frame *f = reply(b, 0, 0);
    if (!f)
        return;
    PUT(f->data, ERROR, CODE, code);
    PUT(f->data, ERROR, DETAIL, detail);
    push(b, f, FRAME_ID(ERROR), LENGTH(ERROR), auth_unbound);
}
#endif

static void set_isotp(brick_link *b, qu8 frame_len, qu8 pad)
{
#ifdef BRICK_NO_ISOTP
    b->tp.frame_len = frame_len;
    b->tp.pad = pad;
#else
    isotp_init(&b->tp, (qu16)(PROTO_ISO_TP_TO_BRICK_BASE + b->node),
               (qu16)(PROTO_ISO_TP_TO_HOST_BASE + b->node), frame_len, pad, isotp_out, b);
#endif
}

void brick_init(brick_link *b, tony_app *app, qu8 node, qu8 frame_len, qu8 pad)
{
    int st;
    memset(b, 0, sizeof *b); /* stopped, nothing queued, heard or paired */
    b->app = app;
    b->node = node; /* checked below, after the store had its say */
    b->next_status = (qu16)hal_now_ms();
    b->tele_every = PROTO_TELEMETRY_EVERY_STEPS;
    b->tele_in = 1; /* Telemetry and Sensors from the first step */
    b->sensors_in = 1;
    b->up_status = UP_DONE_NOT;
    st = store_restore(app, &b->node, &b->auth);
    b->store_ok = (qu8)(st == QC_OK);
    if (b->node > PROTO_MAX_NODE)
        b->node = 1;
    set_isotp(b, frame_len, pad);
    /* A store that is there but fails its check is reported, and the brick
     * starts from the empty table tony_app_init gave it: never a bad one.
     * (The RCX says so in every Status, table_crc_ok 0: it has no room
     * for the Error frame's code.) */
#ifndef BRICK_NO_ISOTP
    if (st == ST(BAD_CRC) || st == ST(BAD_VERSION))
        error(b, (qu8)st, 0);
#endif
}

void brick_pair(brick_link *b, const qu8 *key)
{
    brick_auth *a = &b->auth;
#ifndef BRICK_NO_PAIR /* without Pair, only the boot's built-in key, and only unpaired (port/rcx/main.c) */
    if (a->paired && mac_equal(a->key.k, key, MAC_KEY_BYTES))
        return;
#endif
    mac_key_setup(&a->key, key);
    a->paired = 1;
    keep_auth(b);
}

/* The dump's chunks answer the request being answered now. */

/* A consistent snapshot in tx_buf, the table copied before the first frame
 * goes, signed and bound to the request's tag; returns the transfer's size. */
static qu16 snapshot(brick_link *b, qu8 seq) __attribute__((noinline));
static qu16 snapshot(brick_link *b, qu8 seq)
{
    qu8 *p = BRICK_TX_BUF(b);
    qu16 n = cells(b);
    PUT(p, TABLE_HEADER, VERSION, PROTO_PROTOCOL_VERSION);
    PUT(p, TABLE_HEADER, SEQ, seq);
    PUT(p, TABLE_HEADER, FORMAT, PROTO_TABLE_FORMAT_INT8);
    PUT(p, TABLE_HEADER, N_STATES, b->app->core.n_states);
    PUT(p, TABLE_HEADER, N_ACTIONS, b->app->core.n_actions);
    PUT_AT(p, TABLE_HEADER, STEPS, &b->app->steps);
    PUT(p, TABLE_HEADER, FLAGS, mode_byte(b));
    memcpy(p + BRICK_XFER_HEAD, b->app->table, n);
    crc16_append(p, (qu16)(BRICK_XFER_HEAD + n));
    n = (qu16)(BRICK_XFER_HEAD + n + 2);
    return seal(b, FRAME_ID(TABLE_HEADER), p, n, b->auth.bind);
}

#ifndef BRICK_NO_ISOTP
/* Control dump: by ISO-TP; a brick without it (the RCX) dumps only in
 * chunks, begun by XferBegin (its chunk size the host's), and refuses
 * this (bad_op: brick_control has no dump then). */
static int start_dump(brick_link *b, qu8 seq)
{
    if (isotp_tx_busy(&b->tp))
        return ST(BUSY);
    b->down.active = 0; /* its buffer is about to change */
    return isotp_start(&b->tp, snapshot(b, seq), (qu16)hal_now_ms()) ? QC_OK : ST(BUSY);
}
#endif

/* An upload lands in the ISO-TP buffer (by ISO-TP or in chunks); the live
 * table changes only after every check has passed, in one copy between
 * two control steps. Its trailer's counter must be above the host's last
 * (ISO-TP), or above the last before the XferBegin of its chunks (made
 * before it, for the size the XferBegin carries). Returns the status it
 * acknowledged, bound to the transfer's tag. */
static int finish_upload(brick_link *b, qu16 n, qu8 chunked)
{
    const qu8 *p = BRICK_RX_BUF(b);
    qu16 cn = cells(b);
    qu32 ctr;
    int status = auth_open(&b->auth, FRAME_ID(TABLE_HEADER), p, &n, &ctr);
    qu8 seq = n >= BRICK_XFER_HEAD + 2 ? GET8(p, TABLE_HEADER, SEQ) : 0;
    if (status == QC_OK)
#ifdef BRICK_NO_ISOTP /* every upload comes in chunks */
        status = chunked && ctr > b->up_floor ? QC_OK : ST(STALE);
#else
        status = chunked ? (ctr > b->up_floor ? QC_OK : ST(STALE)) : fresh(b, ctr);
#endif
    if (status != QC_OK)
        ;
    else if (n < BRICK_XFER_HEAD + 2)
        status = ST(BAD_LENGTH);
    else if (GET(p, TABLE_HEADER, VERSION) != PROTO_PROTOCOL_VERSION)
        status = ST(BAD_VERSION);
    else if (GET(p, TABLE_HEADER, FORMAT) != PROTO_TABLE_FORMAT_INT8)
        status = ST(BAD_FORMAT);
    else if (GET(p, TABLE_HEADER, N_STATES) != b->app->core.n_states ||
             GET(p, TABLE_HEADER, N_ACTIONS) != b->app->core.n_actions)
        status = ST(BAD_SHAPE); /* the current task's shape, no other */
    else if (n != BRICK_XFER_HEAD + cn + 2)
        status = ST(BAD_LENGTH);
    else if (!crc16_matches(p, (qu16)(BRICK_XFER_HEAD + cn)))
        status = ST(BAD_CRC);
    if (status == QC_OK) {
        memcpy(b->app->table, p + BRICK_XFER_HEAD, cn);
        qc_episode_start(&b->app->core); /* the old transition is not in this table */
    }
    ack(b, SEQ_CMD(seq, PROTO_UPLOAD_CMD), (qu16)status);
    return status;
}

/* Dump chunks into the reply ring, leaving room for acks. */
static void pump_chunks(brick_link *b)
{
    qu8 i, *buf, len;
    qu16 at;
    proto_frame *f;
    while (b->down.active && (f = reply(b, BRICK_TX_SPARE, b->down.seq)) != 0) {
        if (!chunks_take(&b->down, &i)) {
            if (b->down_again <= 1)
                break;
            b->down_again--; /* the same request once more: another copy of each */
            if (b->down_first == 0xFF)
                chunks_begin(&b->down, b->down.seq, b->down.size, b->down.chunk, 1);
            else
                chunks_resend(&b->down, b->down_first, b->down_bits);
            continue;
        }
        at = chunks_at(&b->down, i);
        len = (qu8)(b->down.size - at < b->down.chunk ? b->down.size - at : b->down.chunk); /* chunks_len's */
        buf = f->data;
        PUT(buf, DOWN_CHUNK, INDEX, i);
        memcpy(buf + CHUNK_HEAD, BRICK_TX_BUF(b) + at, len);
        /* not signed one by one: the dump is, whole, bound to its request
         * (a forged chunk can only make the host ask again) */
        push(b, f, FRAME_ID(DOWN_CHUNK), (qu8)(CHUNK_HEAD + len), 0);
    }
}

/* How many rounds of a request's chunks to send: its copies, at most 4
 * (0 and 1 alike: one round). */
static qu8 again(qu8 copies)
{
    return (qu8)(copies > 4 ? 4 : copies);
}

/* XferBegin: an upload into rx_buf, or a dump from a new snapshot. Chunks
 * fill frames of the link's length; a padded CAN FD bus keeps ISO-TP. */
static int xfer_begin(brick_link *b, const qu8 *d, qu8 seq)
{
    qu8 chunk = GET8(d, XFER_BEGIN, CHUNK);
    qu32 size = GET(d, XFER_BEGIN, SIZE);
    qu8 dump = GET8(d, XFER_BEGIN, DIR) == BRICKRL_MSGS_XFER_BEGIN_DIR_DUMP_CHOICE;
    /* an upload's chunk frames carry a trailer, a dump's do not */
    if (PADDED(b) || chunk > (dump ? FRAME_MAX(b) : BODY_MAX(b)) - CHUNK_HEAD)
        return ST(BAD_LENGTH);
    if (dump) {
        if (TX_BUSY(b) || b->up.active)
            return ST(BUSY); /* an upload under way holds the RCX's one buffer */
        b->down_first = 0xFF;
        b->down_again = again(GET8(d, XFER_BEGIN, COPIES));
        return chunks_begin(&b->down, seq, snapshot(b, seq), chunk, 1) ? QC_OK : ST(BAD_LENGTH);
    }
    if (GET8(d, XFER_BEGIN, DIR) != BRICKRL_MSGS_XFER_BEGIN_DIR_UPLOAD_CHOICE)
        return ST(BAD_OP);
    b->up_status = UP_DONE_NOT;
    b->down.active = 0; /* an upload ends a dump: the RCX has one buffer */
    if (size > ISOTP_MAX || !chunks_begin(&b->up, seq, (qu16)size, chunk, 0)) {
        b->up.active = 0;
        return ST(BAD_LENGTH);
    }
    return QC_OK;
}

static void xfer_state(brick_link *b)
{
    proto_frame *f = reply(b, 0, b->up.seq);
    qu32 bits;
    if (!f)
        return;
    PUT(f->data, XFER_STATE, FIRST, chunks_missing(&b->up, &bits));
    PUT(f->data, XFER_STATE, BITS, bits);
    /* not signed: it steers the host's selective repeat, and what that
     * sends is checked whole (the upload's own trailer) */
    push(b, f, FRAME_ID(XFER_STATE), LENGTH(XFER_STATE), 0);
}

/* The chunk frames and the checks on them, which no Ack answers. */
static void xfer_frame(brick_link *b, const proto_frame *f, qu8 flen, qu8 seq)
{
    const qu8 *d = f->data;
    if (f->id == FRAME_ID(UP_CHUNK)) {
        qu8 i = GET8(d, UP_CHUNK, INDEX), len = (qu8)(flen - CHUNK_HEAD);
        qu32 bits;
        /* (a finished upload's chunks find up inactive: chunks_got refuses them) */
        if (flen < CHUNK_HEAD || seq != b->up.seq || !chunks_got(&b->up, i, len))
            return;
        memcpy(BRICK_RX_BUF(b) + chunks_at(&b->up, i), d + CHUNK_HEAD, len);
        if (chunks_missing(&b->up, &bits) == b->up.n) {
            b->up.active = 0;
            b->up_status = (qu8)finish_upload(b, b->up.size, 1);
        }
    } else if (f->id == FRAME_ID(XFER_CHECK)) {
        qu16 sc = SEQ_CMD(seq, f->id), st = ST(NO_TRANSFER);
        if (seq == b->up.seq) {
            if (b->up_status != UP_DONE_NOT) {
                sc = SEQ_CMD(seq, PROTO_UPLOAD_CMD); /* the answer, again, */
                st = b->up_status;
                /* bound to the upload: its tag, the last bytes it brought */
                memcpy(b->auth.bind, BRICK_RX_BUF(b) + b->up.size - AUTH_TAG, AUTH_TAG);
            } else if (b->up.active) {
                xfer_state(b);
                return;
            }
        }
        ack(b, sc, st);
    } else if (flen >= LENGTH(XFER_RESEND) && b->down.active && seq == b->down.seq) {
        b->down_first = GET8(d, XFER_RESEND, FIRST);
        b->down_bits = GET(d, XFER_RESEND, BITS);
        b->down_again = again(GET8(d, XFER_RESEND, COPIES));
        chunks_resend(&b->down, b->down_first, b->down_bits);
        pump_chunks(b);
    }
}

int brick_control(brick_link *b, qu8 op, qu8 seq)
{
#ifdef BRICK_NO_ISOTP
    (void)seq; /* a dump's: none here */
#endif
    switch (op) {
    case BRICKRL_MSGS_CONTROL_OP_START_CHOICE:
        if (!b->running) /* a repeated start keeps the loop's period */
            b->app->next_ms = hal_now_ms();
        b->running = 1;
        return QC_OK;
    case BRICKRL_MSGS_CONTROL_OP_STOP_CHOICE:
        b->running = 0;
        hal_drive(TONY_STOP, TONY_STOP);
        return QC_OK;
    case BRICKRL_MSGS_CONTROL_OP_RESET_TABLE_CHOICE:
        qc_clear_table(&b->app->core);
        qc_episode_start(&b->app->core);
        return QC_OK;
    case BRICKRL_MSGS_CONTROL_OP_SAVE_CHOICE:
        return store_save(b->app, b->node, &b->auth);
    case BRICKRL_MSGS_CONTROL_OP_RESTORE_CHOICE:
        return store_restore(b->app, &b->node, 0);
#ifndef BRICK_NO_ISOTP /* without ISO-TP a dump begins with XferBegin: Control's dump is bad_op */
    case BRICKRL_MSGS_CONTROL_OP_DUMP_CHOICE:
        return start_dump(b, seq);
#endif
    case BRICKRL_MSGS_CONTROL_OP_GREEDY_CHOICE:
    case BRICKRL_MSGS_CONTROL_OP_LEARN_CHOICE:
        tony_app_set_greedy(b->app, (qu8)(op == BRICKRL_MSGS_CONTROL_OP_GREEDY_CHOICE));
        return QC_OK;
    default:
        return ST(BAD_OP);
    }
}

static int for_me(const brick_link *b, const proto_frame *f)
{
    return f->len >= 1 && (f->data[0] == b->node || f->data[0] == PROTO_BROADCAST_NODE);
}

#ifndef BRICK_NO_PAIR
/* Pair: node, seq, the key, signed with that key. Taken only with a hand
 * on the brick; the Ack is signed with the new key. (The RCX, built with
 * BRICK_NO_PAIR, has its key built in at flash time: no key on the air.) */
static int pair(brick_link *b, const proto_frame *f)
{
    mac_key k;
    const qu8 *key = f->data + LENGTH(PAIR);
    if (f->len != LENGTH(PAIR) + MAC_KEY_BYTES + AUTH_TRAILER)
        return ST(BAD_LENGTH);
    if (!b->pair_open)
        return ST(PAIR_CLOSED);
    mac_key_setup(&k, key);
    if (!auth_check(&k, f->id, f->data, f->len)) /* command() has made its tag the bind */
        return ST(BAD_TAG); /* damaged on the way: the key is not taken */
    brick_pair(b, key);
    return QC_OK;
}
#else
#define pair(b, f) ST(PAIR_CLOSED)
#endif

/* The frame's trailer checked: QC_OK and the body's length in *len, or
 * why it is refused. An unpaired brick takes Ping alone (and Pair); a
 * paired one answers an unsigned Ping too (with a Pong signed but bound
 * to nothing, which no host takes as an answer), and a signed Ping's
 * counter is a nonce, not checked. */
/* Frames that change nothing the brick keeps: Ping and the transfer
 * queries (where is the upload, send these chunks again), taken signed or
 * not, their counters not checked. */
#define QUERY(id) ((id) == FRAME_ID(PING) || (id) == FRAME_ID(XFER_CHECK) || (id) == FRAME_ID(XFER_RESEND))

static int authentic(brick_link *b, const proto_frame *f, qu8 *len)
{
    qu16 body = f->len;
    qu32 ctr;
    int st;
    qu8 query;
    *len = f->len;
    memset(b->auth.bind, 0, AUTH_TAG);
    if (!b->auth.paired)
        return f->id == FRAME_ID(PING) ? QC_OK : ST(NOT_PAIRED);
    st = auth_open(&b->auth, f->id, f->data, &body, &ctr);
    query = QUERY(f->id);
    if (query && st == ST(UNSIGNED))
        return QC_OK;
    if (st == QC_OK)
        *len = (qu8)body;
    if (st || query)
        return st;
    /* The upload's own trailer, made before its XferBegin, is above this;
     * a copy of the XferBegin of the upload under way keeps it. */
    if (f->id == FRAME_ID(XFER_BEGIN) && !(b->up.active && b->up.seq == f->data[1]))
        b->up_floor = b->auth.rx;
    return fresh(b, ctr);
}

/* SetParams' five parameter bytes are qc_params' first five, in order. */
#define PARAM_AT(S, k) (AT(SET_PARAMS, S) == AT(SET_PARAMS, ALGO) + (k) + BYTE_WIDE(SET_PARAMS, S))
typedef char set_params_block[(PARAM_AT(ALGO, 0) && PARAM_AT(ROUNDING, 1) && PARAM_AT(ALPHA, 2) &&
                               PARAM_AT(GAMMA, 3) && PARAM_AT(EPSILON, 4) && offsetof(qc_params, algo) == 0 &&
                               offsetof(qc_params, rounding) == 1 && offsetof(qc_params, alpha) == 2 &&
                               offsetof(qc_params, gamma) == 3 && offsetof(qc_params, epsilon) == 4) ? 1 : -1];

static void pong(brick_link *b, const qu8 *d)
{
    proto_frame *f = reply(b, 0, GET8(d, PING, SEQ));
    qu8 *buf;
    if (!f)
        return;
    buf = f->data;
    PUT(buf, PONG, PROTOCOL_VERSION, PROTO_PROTOCOL_VERSION);
    PUT(buf, PONG, FIRMWARE_VERSION, PROTO_FIRMWARE_VERSION);
    PUT(buf, PONG, N_STATES, b->app->core.n_states);
    PUT(buf, PONG, N_ACTIONS, b->app->core.n_actions);
    PUT(buf, PONG, RUNNING, (qu8)(mode_byte(b) | BITS(PONG, PAIRED, b->auth.paired))); /* and MODE */
    PUT(buf, PONG, HOST_VERSION_SEEN, GET8(d, PING, HOST_VERSION));
    PUT_AT(buf, PONG, COUNTER, &b->auth.rx);
    answer(b, f, FRAME_ID(PONG), LENGTH(PONG));
}

/* A command shorter than its message: refused (bad_length). */
#define NEED(M)                 \
    if (len < LENGTH(M))        \
        goto short_frame

static void command(brick_link *b, const proto_frame *f)
{
    const qu8 *d = f->data;
    qu8 seq = f->len >= 2 ? d[1] : 0, len;
    qu16 sc = SEQ_CMD(seq, f->id);
    int st;
    qc_params p;
    if (f->id == FRAME_ID(PAIR)) {
        memcpy(b->auth.bind, f->len >= AUTH_TRAILER ? d + f->len - AUTH_TAG : auth_unbound, AUTH_TAG);
        st = pair(b, f);
        goto answer;
    }
    st = authentic(b, f, &len);
    if (st) {
        /* Refused and said why, unless no one could take the answer: a
         * broadcast (another host's, for its own bricks) or a chunk. */
        if (d[0] != PROTO_BROADCAST_NODE && f->id != FRAME_ID(UP_CHUNK))
            goto answer;
        b->errors++;
        return;
    }
    p = b->app->core.p;
    switch (f->id) {
    case FRAME_ID(UP_CHUNK):
    case FRAME_ID(XFER_CHECK):
    case FRAME_ID(XFER_RESEND):
        if (len >= 2)
            xfer_frame(b, f, len, seq);
        return;
    case FRAME_ID(PING):
        NEED(PING);
        pong(b, d);
        return;
    case FRAME_ID(CONTROL):
        NEED(CONTROL);
        st = brick_control(b, GET8(d, CONTROL, OP), seq);
#ifndef BRICK_NO_ISOTP /* without ISO-TP, Control's dump is refused */
        /* a dump under way is its own answer: no ack spends the link's time */
        if (st == QC_OK && GET8(d, CONTROL, OP) == BRICKRL_MSGS_CONTROL_OP_DUMP_CHOICE)
            return;
#endif
        break;
    case FRAME_ID(XFER_BEGIN):
        /* taken, if too short: a dump's chunks follow its Ack */
        st = len < LENGTH(XFER_BEGIN) ? ST(BAD_LENGTH) : xfer_begin(b, d, seq);
        ack(b, sc, (qu16)st);
        pump_chunks(b);
        return;
    case FRAME_ID(SET_PARAMS):
        NEED(SET_PARAMS);
        memcpy(&p, d + AT(SET_PARAMS, ALGO), 5); /* algo, rounding, alpha, gamma, epsilon */
        st = tony_app_set(b->app, &p, GET8(d, SET_PARAMS, TASK));
        break;
    case FRAME_ID(SET_SEED):
        NEED(SET_SEED);
        p.seed = GET(d, SET_SEED, SEED);
        st = qc_set_params(&b->app->core, &p);
        break;
    case FRAME_ID(SET_NODE): {
        qu8 to;
        NEED(SET_NODE);
        to = (qu8)GET(d, SET_NODE, NEW_NODE);
        if (GET(d, SET_NODE, NEW_NODE) > PROTO_MAX_NODE) {
            st = ST(BAD_NODE);
        } else if (to != b->node && heard(b, to)) {
            st = ST(NODE_TAKEN);
        } else {
            /* answered from the id the host addressed, then renamed */
            ack(b, sc, (qu16)store_save(b->app, to, &b->auth));
            b->node = to;
#ifndef BRICK_NO_ISOTP
            set_isotp(b, b->tp.frame_len, b->tp.pad);
#endif
            return;
        }
        break;
    }
    default:
        st = ST(UNKNOWN_COMMAND);
        break;
    short_frame:
        st = ST(BAD_LENGTH);
    }
answer:
    ack(b, sc, (qu16)st);
}

void brick_rx(brick_link *b, const proto_frame *f)
{
#ifndef BRICK_NO_ISOTP
    if (f->id == b->tp.rx_id) {
        int ev;
        host_turn(b); /* the host spoke to this brick */
        ev = isotp_on_frame(&b->tp, f, (qu16)hal_now_ms());
        if (ev == ISOTP_RX_DONE) {
            if (b->auth.paired)
                finish_upload(b, b->tp.rx_len, 0);
            else
                ack(b, SEQ_CMD(0, PROTO_UPLOAD_CMD), ST(NOT_PAIRED));
        } else if (ev == ISOTP_RX_ERROR) {
            memset(b->auth.bind, 0, AUTH_TAG);
            ack(b, SEQ_CMD(0, PROTO_UPLOAD_CMD), ST(BAD_LENGTH) | DETAIL(1));
        }
        return;
    }
#endif
    /* Only the ids the DBC has the host send (gen.py writes the list):
     * replies of other bricks and other hosts' traffic are not ours. */
    if (!BRICKRL_MSGS_FROM_HOST(f->id)) {
        overhear(b, f);
        return;
    }
    if (!for_me(b, f))
        return;
    host_turn(b); /* the host spoke to this brick */
    command(b, f);
}

/* Telemetry's state, action, reward and explored, and Sensors' six bytes
 * after its node, lie in tony_app in the same order: one copy each. */
#define TELE_AT(S, k) (AT(TELEMETRY, S) == AT(TELEMETRY, STATE) + (k) + BYTE_WIDE(TELEMETRY, S))
#define APP_AT(f, k) (offsetof(tony_app, f) == offsetof(tony_app, last_state) + (k))
typedef char telemetry_block[(TELE_AT(STATE, 0) && TELE_AT(ACTION, 1) && TELE_AT(REWARD, 2) && TELE_AT(EXPLORED, 3) &&
                              APP_AT(last_action, 1) && APP_AT(last_reward, 2) && APP_AT(last_explored, 3) &&
                              BRICKRL_MSGS_TELEMETRY_EXPLORED_SHIFT == 0) ? 1 : -1];
#define SENS_AT(S, k) (AT(SENSORS, S) == 1 + (k) + BYTE_WIDE(SENSORS, S))
#define SENSE_AT(f, k) (offsetof(tony_app, f) == offsetof(tony_app, last_sense) + (k))
typedef char sensors_block[(SENS_AT(LIGHT_LEFT, 0) && SENS_AT(LIGHT_RIGHT, 1) && SENS_AT(FRONT, 2) && SENS_AT(REAR, 3) &&
                            SENS_AT(MOTOR_A, 4) && SENS_AT(MOTOR_C, 5) && LENGTH(SENSORS) == 7 &&
                            SENSE_AT(last_sense.light_left, 0) && SENSE_AT(last_sense.light_right, 1) &&
                            SENSE_AT(last_sense.front, 2) && SENSE_AT(last_sense.rear, 3) &&
                            SENSE_AT(motor_a, 4) && SENSE_AT(motor_c, 5)) ? 1 : -1];

/* After a step: Telemetry every tele_every steps, Sensors every
 * SensorsEverySteps, each from the first step; counted down, as the H8/300
 * has no 32-bit divide of its own. */
static void telemetry(brick_link *b)
{
    const tony_app *a = b->app;
    qu8 *buf = b->unsol_data[UN_TELEMETRY];
    if (b->tele_every && --b->tele_in == 0) {
        b->tele_in = b->tele_every;
        PUT(buf, TELEMETRY, NODE, b->node);
        PUT(buf, TELEMETRY, STEP, a->steps - 1);
        memcpy(buf + AT(TELEMETRY, STATE), &a->last_state, 4); /* state, action, reward, explored */
        buf[AT(TELEMETRY, EXPLORED)] &= BRICKRL_MSGS_TELEMETRY_EXPLORED_MASK;
        HOLD(b, UN_TELEMETRY);
    }
#if PROTO_SENSORS_EVERY_STEPS
    if (--b->sensors_in == 0) {
        b->sensors_in = PROTO_SENSORS_EVERY_STEPS;
        buf = b->unsol_data[UN_SENSORS];
        PUT(buf, SENSORS, NODE, b->node);
        memcpy(buf + AT(SENSORS, LIGHT_LEFT), &a->last_sense, 6); /* the lights, the bumpers, the motors */
        HOLD(b, UN_SENSORS);
    }
#endif
}

void brick_poll(brick_link *b)
{
    qu32 now = hal_now_ms();
#ifndef BRICK_NO_ISOTP
    int ev = isotp_poll(&b->tp, (qu16)now);
    if (ev == ISOTP_RX_ERROR || ev == ISOTP_TX_ERROR)
        error(b, ST(BAD_LENGTH), (qu8)ev);
#endif
    hushed(b); /* seen every pass: the window's 16-bit deadline never wraps */
    if (MS16_REACHED(now, b->next_status)) {
        qu8 *buf = b->unsol_data[UN_STATUS], i;
        PUT(buf, STATUS, NODE, b->node);
        PUT(buf, STATUS, RUNNING, mode_byte(b)); /* and MODE */
        PUT_AT(buf, STATUS, STEPS, &b->app->steps);
        PUT(buf, STATUS, ERRORS, b->errors);
        PUT(buf, STATUS, TABLE_CRC_OK, b->store_ok);
        HOLD(b, UN_STATUS);
        b->next_status = (qu16)(now + PROTO_STATUS_PERIOD_MS);
        for (i = 0; i < sizeof b->heard[0]; i++) { /* the period over: [0] to [1], [0] emptied */
            b->heard[1][i] = b->heard[0][i];
            b->heard[0][i] = 0;
        }
    }
    if (b->running && (qs32)(now - b->app->next_ms) >= 0) {
        if (tony_app_step(b->app) == QC_OK)
            telemetry(b);
    }
}
