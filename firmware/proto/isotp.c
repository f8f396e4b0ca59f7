#include "isotp.h"

#define ST_IDLE ISOTP_IDLE
#define ST_WAIT_FC 1
#define ST_SENDING 2
#define ST_RECEIVING 1


#ifndef ISOTP_NO_PAD
/* CAN FD data lengths above 8; a frame is padded up to the next one. */
static qu8 fd_length(qu8 n)
{
    static const qu8 sizes[] = {8, 12, 16, 20, 24, 32, 48, 64};
    qu8 i;
    for (i = 0; i < sizeof sizes; i++)
        if (n <= sizes[i])
            return n <= 8 ? n : sizes[i];
    return 64;
}
#endif

static int emit(isotp_link *l, proto_frame *f)
{
#ifndef ISOTP_NO_PAD
    qu8 want = l->pad && l->frame_len > 8 ? fd_length(f->len) : f->len;
    while (f->len < want)
        f->data[f->len++] = ISOTP_PAD;
#endif
    f->id = l->tx_id;
    return l->send(l->ctx, f);
}

void isotp_init(isotp_link *l, qu16 rx_id, qu16 tx_id, qu8 frame_len, qu8 pad, frame_send send,
                void *ctx)
{
    l->pad = pad;
    l->rx_id = rx_id;
    l->tx_id = tx_id;
    l->frame_len = frame_len > 8 ? FRAME_MAX_DATA : 8;
    l->send = send;
    l->ctx = ctx;
    l->rx_state = ST_IDLE;
    l->tx_state = ST_IDLE;
    l->rx_len = 0;
}

static void copy(qu8 *dst, const qu8 *src, qu16 n)
{
    while (n--)
        *dst++ = *src++;
}

int isotp_start(isotp_link *l, qu16 tx_len, qu16 now)
{
    proto_frame f;
    qu8 fl = l->frame_len, first;
    if (l->tx_state != ST_IDLE || tx_len == 0 || tx_len > ISOTP_MAX)
        return 0;
    if (tx_len <= 7 || (fl > 8 && tx_len <= (qu16)(fl - 2))) {
        qu8 head = tx_len <= 7 ? 1 : 2;
        f.data[0] = (qu8)(tx_len <= 7 ? tx_len : 0);
        f.data[1] = (qu8)tx_len;
        copy(f.data + head, l->tx_buf, tx_len);
        f.len = (qu8)(head + tx_len);
        return emit(l, &f);
    }
    first = (qu8)(fl - 2);
    f.data[0] = (qu8)(0x10 | (tx_len >> 8));
    f.data[1] = (qu8)tx_len;
    copy(f.data + 2, l->tx_buf, first);
    f.len = fl;
    if (!emit(l, &f))
        return 0;
    l->tx_len = tx_len;
    l->tx_pos = first;
    l->tx_sn = 1;
    l->tx_state = ST_WAIT_FC;
    l->tx_deadline = (qu16)(now + ISOTP_TIMEOUT);
    return 1;
}

static void flow_control(isotp_link *l, qu8 status)
{
    proto_frame f;
    f.data[0] = (qu8)(0x30 | status);
    f.data[1] = 0; /* block size: everything */
    f.data[2] = 0; /* STmin */
    f.len = 3;
    emit(l, &f);
}

static int on_fc(isotp_link *l, const proto_frame *f, qu16 now)
{
    qu8 status;
    if (l->tx_state != ST_WAIT_FC || f->len < 3)
        return ISOTP_NONE;
    status = (qu8)(f->data[0] & 0x0F);
    if (status == 1) { /* wait */
        l->tx_deadline = (qu16)(now + ISOTP_TIMEOUT);
        return ISOTP_NONE;
    }
    if (status != 0) { /* overflow or invalid */
        l->tx_state = ST_IDLE;
        return ISOTP_TX_ERROR;
    }
    l->tx_bs = f->data[1];
    l->tx_bs_left = f->data[1];
    /* 0xF1..0xF9 are 100..900 us: one tick of a millisecond clock */
    l->tx_stmin = f->data[2] <= 0x7F ? f->data[2] : 1;
    l->tx_state = ST_SENDING;
    l->tx_next = (qu16)now;
    return isotp_poll(l, now);
}

int isotp_poll(isotp_link *l, qu16 now)
{
    if (l->tx_state == ST_WAIT_FC && MS16_PAST(now, l->tx_deadline)) {
        l->tx_state = ST_IDLE;
        return ISOTP_TX_ERROR;
    }
    if (l->rx_state == ST_RECEIVING && MS16_PAST(now, l->rx_deadline)) {
        l->rx_state = ST_IDLE;
        return ISOTP_RX_ERROR;
    }
    while (l->tx_state == ST_SENDING && MS16_REACHED(now, l->tx_next)) {
        proto_frame f;
        qu16 left = (qu16)(l->tx_len - l->tx_pos);
        qu16 room = (qu16)(l->frame_len - 1);
        qu8 n = (qu8)(left < room ? left : room);
        f.data[0] = (qu8)(0x20 | (l->tx_sn & 0x0F));
        copy(f.data + 1, l->tx_buf + l->tx_pos, n);
        f.len = (qu8)(1 + n);
        if (!emit(l, &f))
            return ISOTP_NONE; /* link full: try again on the next poll */
        l->tx_pos = (qu16)(l->tx_pos + n);
        l->tx_sn = (qu8)((l->tx_sn + 1) & 0x0F);
        l->tx_next = (qu16)(now + l->tx_stmin);
        if (l->tx_pos >= l->tx_len) {
            l->tx_state = ST_IDLE;
            return ISOTP_TX_DONE;
        }
        if (l->tx_bs && --l->tx_bs_left == 0) {
            l->tx_state = ST_WAIT_FC;
            l->tx_deadline = (qu16)(now + ISOTP_TIMEOUT);
        }
    }
    return ISOTP_NONE;
}

int isotp_on_frame(isotp_link *l, const proto_frame *f, qu16 now)
{
    qu8 type, head, n;
    qu16 len;
    if (f->id != l->rx_id || f->len < 1)
        return ISOTP_NONE;
    type = (qu8)(f->data[0] >> 4);
    if (type == 3)
        return on_fc(l, f, now);
    if (type == 0) { /* single frame; a new transfer replaces an unfinished one */
        int was = l->rx_state;
        len = (qu16)(f->data[0] & 0x0F);
        head = 1;
        if (len == 0 && f->len >= 2) {
            len = f->data[1];
            head = 2;
        }
        l->rx_state = ST_IDLE;
        if (len == 0 || len > ISOTP_MAX || head + len > f->len)
            return was ? ISOTP_RX_ERROR : ISOTP_NONE;
        copy(l->rx_buf, f->data + head, len);
        l->rx_len = len;
        return ISOTP_RX_DONE;
    }
    if (type == 1) { /* first frame */
        if (f->len < 8)
            return ISOTP_NONE;
        len = (qu16)(((qu16)(f->data[0] & 0x0F) << 8) | f->data[1]);
        l->rx_state = ST_IDLE;
        n = (qu8)(f->len - 2);
        if (len <= n) /* would have been a single frame: malformed */
            return ISOTP_RX_ERROR;
        if (len > ISOTP_MAX) {
            flow_control(l, 2); /* overflow: the sender gives up */
            return ISOTP_RX_ERROR;
        }
        copy(l->rx_buf, f->data + 2, n);
        l->rx_got = n;
        l->rx_len = len;
        l->rx_sn = 1;
        l->rx_state = ST_RECEIVING;
        l->rx_deadline = (qu16)(now + ISOTP_TIMEOUT);
        flow_control(l, 0);
        return ISOTP_NONE;
    }
    if (type == 2 && l->rx_state == ST_RECEIVING) {
        qu16 left = (qu16)(l->rx_len - l->rx_got);
        if ((f->data[0] & 0x0F) != l->rx_sn) {
            l->rx_state = ST_IDLE;
            return ISOTP_RX_ERROR;
        }
        n = (qu8)(f->len - 1);
        if (n > left)
            n = (qu8)left; /* padding */
        copy(l->rx_buf + l->rx_got, f->data + 1, n);
        l->rx_got = (qu16)(l->rx_got + n);
        l->rx_sn = (qu8)((l->rx_sn + 1) & 0x0F);
        l->rx_deadline = (qu16)(now + ISOTP_TIMEOUT);
        if (l->rx_got >= l->rx_len) {
            l->rx_state = ST_IDLE;
            return ISOTP_RX_DONE;
        }
    }
    return ISOTP_NONE;
}
