/* The brick's end of the host protocol (protocol/brickrl.dbc): commands in,
 * acks, telemetry and table transfers out. Transport-free: the port feeds
 * it frames and sends the frames it hands back; time is the HAL's clock. */
#ifndef BRICK_LINK_H
#define BRICK_LINK_H

#include "isotp.h"
#include "tony_app.h"

#define BRICK_TXQ 8
#define BRICK_XFER_HEAD 10 /* TableHeader's length in the DBC (checked at build) */

typedef struct {
    tony_app *app;
    qu8 node;
    qu8 running;
    qu8 errors;
    qu8 store_ok;
    qu8 sensors_in; /* steps to the next Sensors message */
    qu16 next_status; /* 16-bit ms: the period is far below the 32 s wrap */
    isotp_link tp;
    proto_frame txq[BRICK_TXQ];
    qu8 tx_head, tx_count;
} brick_link;

/* frame_len 8 (classic CAN) or 64; pad: pad long frames to CAN FD sizes. */
void brick_init(brick_link *b, tony_app *app, qu8 node, qu8 frame_len, qu8 pad);
/* A frame from the transport. */
void brick_rx(brick_link *b, const proto_frame *f);
/* Timers (ISO-TP, heartbeat) and, when running and due, one control step. */
void brick_poll(brick_link *b);
/* A Control op (BRICKRL_MSGS_CONTROL_OP_*) from the brick itself, its
 * buttons say; returns the status the host would have been sent. */
int brick_control(brick_link *b, qu8 op, qu8 seq);
/* The next frame to send; 0 when there is none. */
int brick_tx(brick_link *b, proto_frame *out);

#endif
