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

/* Every signal of these is written or read below; only Telemetry.reward is
 * signed (the app's qs8 last_reward), every other one unsigned. */
MESSAGE_HAS(ACK, 5, 0);
MESSAGE_HAS(ERROR, 3, 0);
MESSAGE_HAS(PING, 3, 0);
MESSAGE_HAS(PONG, 12, 0);
MESSAGE_HAS(CONTROL, 3, 0);
MESSAGE_HAS(SET_PARAMS, 8, 0);
MESSAGE_HAS(SET_SEED, 3, 0);
MESSAGE_HAS(SET_NODE, 3, 0);
MESSAGE_HAS(TELEMETRY, 6, 1);
MESSAGE_HAS(SENSORS, 7, 0);
MESSAGE_HAS(STATUS, 6, 0);
MESSAGE_HAS(TABLE_HEADER, 7, 0);
MESSAGE_HAS(XFER_BEGIN, 6, 0);
MESSAGE_HAS(UP_CHUNK, 3, 0);
MESSAGE_HAS(XFER_CHECK, 2, 0);
MESSAGE_HAS(XFER_RESEND, 5, 0);
MESSAGE_HAS(XFER_STATE, 4, 0);
MESSAGE_HAS(DOWN_CHUNK, 3, 0);
MESSAGE_HAS(PAIR, 3, 0);
MESSAGE_HAS(PAIR_REPLY, 3, 0);
SIGNED_IN_CODE(TELEMETRY, REWARD);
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

/* Pong's paired flag and task are bits of the same byte. */
typedef char paired_beside_mode[(AT(PONG, PAIRED) == AT(PONG, RUNNING) && AT(PONG, TASK) == AT(PONG, RUNNING)) ? 1
                                                                                                          : -1];

/* running and mode share a byte in Pong and Status, in the same places;
 * a dump's header flags carry them alike (bit 0 running, bit 1 greedy). */
#define SAME_BITS(S) (BRICKRL_MSGS_PONG_##S##_SHIFT == BRICKRL_MSGS_STATUS_##S##_SHIFT)
typedef char mode_shares_running_byte[(AT(PONG, MODE) == AT(PONG, RUNNING) && AT(STATUS, MODE) == AT(STATUS, RUNNING) &&
                                       SAME_BITS(RUNNING) && SAME_BITS(MODE) &&
                                       BRICKRL_MSGS_STATUS_RUNNING_SHIFT == 0 && BRICKRL_MSGS_STATUS_MODE_SHIFT == 1) ? 1 : -1];


/* The parts, in the order each needs the one before (all static, one unit):
 * replies and scheduling, node ids, then (after the brick's start) transfers
 * and dispatch; this file keeps the lifecycle and the poll. */
#define BRICK_LINK_UNIT
#include "link_replies.c"
#include "link_nodes.c"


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
#include "link_transfers.c"
#include "link_dispatch.c"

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
                            SENS_AT(MOTOR_A, 4) && SENS_AT(MOTOR_C, 5) && LENGTH(SENSORS) >= 7 &&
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
        /* A transfer's state ends with it: done, refused, or, here, when
         * no frame of it came for XferIdleMs (a host that has what it
         * wanted says nothing more). */
        if (b->xfer_idle < PROTO_XFER_IDLE_MS / PROTO_STATUS_PERIOD_MS)
            b->xfer_idle++;
        else
            b->up.active = b->down.active = 0;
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
