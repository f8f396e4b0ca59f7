/* ISO 15765-2 (ISO-TP), one channel, normal addressing: frames of 8 bytes
 * (classic CAN) or up to 64 (CAN FD sizes, for byte streams). The brick
 * receives into rx_buf and sends from tx_buf; both stay the caller's to
 * read or fill between transfers. Tested against python can-isotp. */
#ifndef ISOTP_H
#define ISOTP_H

#include "frame.h"

#ifndef ISOTP_MAX
#define ISOTP_MAX 668     /* largest message either way: a 72 x 9 table transfer, signed */
#endif
#define ISOTP_TIMEOUT 1000 /* N_Bs and N_Cr, ms */
#define ISOTP_PAD 0xCC

/* Deadlines on a 16-bit millisecond clock, wrap-safe for waits under 32 s:
 * t has passed d, or reached it. */
#define MS16_PAST(t, d) ((qs16)(qu16)((qu16)(t) - (d)) > 0)
#define MS16_REACHED(t, d) ((qs16)(qu16)((qu16)(t) - (d)) >= 0)

/* isotp_on_frame results */
#define ISOTP_NONE 0
#define ISOTP_RX_DONE 1  /* rx_buf holds rx_len bytes */
#define ISOTP_RX_ERROR 2 /* a transfer was abandoned: bad sequence, overflow */
#define ISOTP_TX_DONE 3
#define ISOTP_TX_ERROR 4

typedef int (*frame_send)(void *ctx, const proto_frame *f); /* 1: accepted */

typedef struct {
    qu16 rx_id, tx_id;
    qu8 frame_len;
    qu8 pad; /* pad frames over 8 bytes to CAN FD sizes (a real CAN FD bus;
              * builds with ISOTP_NO_PAD, the RCX's, never pad) */
    frame_send send;
    void *ctx;
    qu8 rx_state, rx_sn;
    qu16 rx_len, rx_got;
    qu16 rx_deadline; /* 16-bit milliseconds: timeouts are far below the 32 s wrap */
    qu8 tx_state, tx_sn, tx_bs, tx_bs_left, tx_stmin;
    qu16 tx_len, tx_pos;
    qu16 tx_deadline, tx_next;
    qu8 rx_buf[ISOTP_MAX];
    qu8 tx_buf[ISOTP_MAX];
} isotp_link;

/* frame_len 8: classic CAN; 64: CAN FD sizes, padded when pad is set
 * (byte links carry any length, so they send no padding). */
void isotp_init(isotp_link *l, qu16 rx_id, qu16 tx_id, qu8 frame_len, qu8 pad, frame_send send,
                void *ctx);
/* now: the millisecond clock's low 16 bits (timeouts are far below the
 * 65 s wrap, and the H8/300 passes 16 bits in one register). */
/* Starts sending tx_len bytes the caller put in tx_buf; 0 when busy or too long. */
int isotp_start(isotp_link *l, qu16 tx_len, qu16 now);
#define ISOTP_IDLE 0 /* rx_state and tx_state between transfers */
#define isotp_tx_busy(l) ((l)->tx_state != ISOTP_IDLE) /* a macro: one byte test */
/* A frame with id rx_id; returns one of the ISOTP_ results. */
int isotp_on_frame(isotp_link *l, const proto_frame *f, qu16 now);
/* Sends what flow control allows and enforces timeouts. */
int isotp_poll(isotp_link *l, qu16 now);

#endif
