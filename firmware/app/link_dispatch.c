/* link_dispatch.c: dispatch -- Control, Pair, the signature check and every
 * command, and brick_rx, where frames come in
 * One part of brick_link.c, which includes it: the brick's end of the
 * protocol is one translation unit, so its helpers stay static and the
 * RCX build (gcc 3.4, unit at a time) inlines them as before. */
#ifndef BRICK_LINK_UNIT
#error "link_dispatch.c is part of brick_link.c: compile that, not this"
#endif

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


#ifdef BRICK_NO_PAIR
/* The RCX has its key built in at flash time: no Pair, no key on the air. */
#define pair(b, f, replied) ST(PAIR_CLOSED)
#else
#include "link_pair.c"
#endif

/* The frame's trailer checked: QC_OK and the body's length in *len, or
 * why it is refused. An unpaired brick takes Ping alone (and Pair, before
 * this). A paired one takes only frames signed with its key and, but for
 * Ping, fresh: the transfer queries too, or one unsigned XferResend would
 * have it send a whole dump again. A Ping's counter is a nonce (a host
 * that lost its counter learns the brick's from the Pong), so a replayed
 * Ping is answered, with a Pong bound to a nonce no host is waiting for.
 * After a bad tag no tag is checked for AuthHoldoffMs: guesses at a tag
 * come no faster than that on any link (protocol/README.md, "Guessing").
 * BRICK_AIR_BOUNDS_GUESSES (the RCX): its medium is slower than that
 * already (a signed frame is over 60 ms of IR), so the code is left out. */
static int authentic(brick_link *b, const proto_frame *f, qu8 *len)
{
    qu16 body = f->len;
    qu32 ctr;
    int st;
    memset(b->auth.bind, 0, AUTH_TAG);
    if (!b->auth.paired) {
        *len = f->len;
        return f->id == FRAME_ID(PING) ? QC_OK : ST(NOT_PAIRED);
    }
#ifndef BRICK_AIR_BOUNDS_GUESSES
    if (b->tag_hold && !MS16_REACHED((qu16)hal_now_ms(), b->tag_hold_end))
        return ST(BAD_TAG);
#endif
    st = auth_open(&b->auth, f->id, f->data, &body, &ctr);
#ifndef BRICK_AIR_BOUNDS_GUESSES
    b->tags_checked++;
    b->tag_hold = (qu8)(st == ST(BAD_TAG));
    b->tag_hold_end = (qu16)(hal_now_ms() + PROTO_AUTH_HOLDOFF_MS);
#endif
    *len = (qu8)body;
    if (st || f->id == FRAME_ID(PING))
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
    PUT(buf, PONG, RUNNING, /* and MODE, PAIRED, TASK */
        (qu8)(mode_byte(b) | BITS(PONG, PAIRED, b->auth.paired) | BITS(PONG, TASK, b->app->task_id)));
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
#ifndef BRICK_NO_PAIR
        qu8 replied;
#endif
        memcpy(b->auth.bind, f->len >= AUTH_TRAILER ? d + f->len - AUTH_TAG : auth_unbound, AUTH_TAG);
        st = pair(b, f, &replied);
#ifndef BRICK_NO_PAIR
        if (replied)
            return; /* a PairReply went out */
#endif
        goto answer;
    }
    if (authentic(b, f, &len)) {
        /* Refused in silence, counted in Status's errors: an answer would
         * spend the brick's air on whoever sends bad frames, and tell a
         * guesser how it fared. */
        b->errors++; /* it wraps: a host watching takes the difference */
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
                b->errors++; /* not_paired, in silence as every refusal of a frame's signature */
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
    /* a CAN FD length or nothing (protocol/README.md, "Frame lengths") */
    if (!(f->len <= 8 || (f->len <= 24 && !(f->len & 3)) || f->len == 32 || f->len == 48 || f->len == 64)) {
        b->errors++;
        return;
    }
    command(b, f);
}
