/* link_transfers.c: transfers -- table dumps and verified uploads, by ISO-TP or in
 * chunks with selective repeat (chunks.c)
 * One part of brick_link.c, which includes it: the brick's end of the
 * protocol is one translation unit, so its helpers stay static and the
 * RCX build (gcc 3.4, unit at a time) inlines them as before. */
#ifndef BRICK_LINK_UNIT
#error "link_transfers.c is part of brick_link.c: compile that, not this"
#endif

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
#ifndef BRICK_NO_ISOTP
    /* ISO-TP's frames are not signed: an upload whose own trailer fails
     * came from no one this brick answers (refused in silence, counted) */
    if (!chunked && (status == ST(UNSIGNED) || status == ST(BAD_TAG) || status == ST(STALE))) {
        b->errors++;
        return status;
    }
#endif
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
         * (a forged chunk can only make the host ask again). Every chunk
         * frame is a whole chunk's length, the host's chosen CAN FD one:
         * the last one's data are followed by 0s (reply() zeroed it). */
        push(b, f, FRAME_ID(DOWN_CHUNK), (qu8)(CHUNK_HEAD + b->down.chunk), 0);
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
    b->xfer_idle = 0;
    /* an upload's chunk frames carry a trailer, a dump's do not */
    if (PADDED(b) || chunk > (dump ? FRAME_MAX(b) : BODY_MAX(b)) - CHUNK_HEAD)
        return ST(BAD_LENGTH);
    if (dump) {
        if (TX_BUSY(b) || b->up.active)
            return ST(BUSY); /* an upload under way holds the RCX's one buffer */
        /* A copy of the XferBegin of the dump under way (a host on a bad
         * link sends several): acknowledged, the dump kept. A new snapshot
         * would be signed anew, and the chunks already sent would belong to
         * a transfer whose trailer no longer matches them. */
        if (b->down.active && b->down.seq == seq)
            return QC_OK;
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
    b->xfer_idle = 0;
    if (f->id == FRAME_ID(UP_CHUNK)) {
        qu8 i = GET8(d, UP_CHUNK, INDEX), len = chunks_len(&b->up, i);
        qu32 bits;
        /* The chunk's length is the transfer's: the last chunk's frame is
         * padded to a CAN FD length after it (signed: the tag covers the
         * padding). A finished upload's chunks find up inactive: chunks_got
         * refuses them. */
        if (flen < CHUNK_HEAD + len || seq != b->up.seq || !chunks_got(&b->up, i, len))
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
