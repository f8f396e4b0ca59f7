/* link_replies.c: replies and scheduling -- the reply ring, sealing, acks, the
 * host's turn and what goes out next (brick_tx)
 * One part of brick_link.c, which includes it: the brick's end of the
 * protocol is one translation unit, so its helpers stay static and the
 * RCX build (gcc 3.4, unit at a time) inlines them as before. */
#ifndef BRICK_LINK_UNIT
#error "link_replies.c is part of brick_link.c: compile that, not this"
#endif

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
        /* a message's bytes past its last signal are padding (to a CAN FD
         * length with the trailer: brickrl.dbc), and padding is 0 */
        memset(f->data, 0, sizeof f->data);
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
