#include "brick_link.h"
#include "brickrl_msgs.h"
#include "crc16.h"
#include "hal.h"
#include "proto_consts.h"
#include "store.h"

#define CELLS (TONY_STATES * TONY_ACTIONS)
#define XFER_SIZE (BRICK_XFER_HEAD + CELLS + 2)
#define ST(name) ((int)BRICKRL_MSGS_ACK_STATUS_##name##_CHOICE)

typedef char xfer_head_matches_dbc[(BRICK_XFER_HEAD == BRICKRL_MSGS_TABLE_HEADER_LENGTH) ? 1 : -1];
typedef char xfer_fits_isotp[(XFER_SIZE <= ISOTP_MAX) ? 1 : -1];

/* Keep room for acks and transfers: telemetry may not fill the queue. */
#define RESERVED 3

static int enqueue(brick_link *b, qu16 id, const qu8 *data, int len, qu8 reserve)
{
    proto_frame *f;
    qu8 i;
    if (len < 0 || b->tx_count + reserve >= BRICK_TXQ) {
        b->drops++;
        return 0;
    }
    f = &b->txq[(qu8)((b->tx_head + b->tx_count) % BRICK_TXQ)];
    f->id = id;
    f->len = (qu8)len;
    for (i = 0; i < (qu8)len; i++)
        f->data[i] = data[i];
    b->tx_count++;
    return 1;
}

static int isotp_out(void *ctx, const proto_frame *f)
{
    return enqueue((brick_link *)ctx, f->id, f->data, f->len, 0);
}

int brick_tx(brick_link *b, proto_frame *out)
{
    if (!b->tx_count)
        return 0;
    *out = b->txq[b->tx_head];
    b->tx_head = (qu8)((b->tx_head + 1) % BRICK_TXQ);
    b->tx_count--;
    return 1;
}

static void ack(brick_link *b, qu8 seq, qu8 cmd, int status, qu8 detail)
{
    struct brickrl_msgs_ack_t m;
    qu8 buf[8];
    m.node = b->node;
    m.seq = seq;
    m.cmd = cmd;
    m.status = (qu8)status;
    m.detail = detail;
    enqueue(b, BRICKRL_MSGS_ACK_FRAME_ID, buf, brickrl_msgs_ack_pack(buf, &m, sizeof buf), 0);
    if (status)
        b->errors++;
}

static void set_isotp(brick_link *b, qu8 frame_len, qu8 pad)
{
    isotp_init(&b->tp, (qu16)(PROTO_ISO_TP_TO_BRICK_BASE + b->node),
               (qu16)(PROTO_ISO_TP_TO_HOST_BASE + b->node), frame_len, pad, isotp_out, b);
}

void brick_init(brick_link *b, tony_app *app, qu8 node, qu8 frame_len, qu8 pad, qu32 now)
{
    int st;
    b->app = app;
    b->node = node <= PROTO_MAX_NODE ? node : 1;
    b->running = 0;
    b->errors = 0;
    b->drops = 0;
    b->tx_head = 0;
    b->tx_count = 0;
    b->next_status = now;
    st = store_restore(app, &b->node);
    b->store_ok = (qu8)(st == QC_OK);
    if (b->node > PROTO_MAX_NODE)
        b->node = 1;
    set_isotp(b, frame_len, pad);
    /* A store that is there but fails its check is reported, and the brick
     * starts from the empty table tony_app_init gave it: never a bad one. */
    if (st == ST(BAD_CRC) || st == ST(BAD_VERSION)) {
        struct brickrl_msgs_error_t e;
        qu8 buf[8];
        e.node = b->node;
        e.code = (qu8)st;
        e.detail = 0;
        enqueue(b, BRICKRL_MSGS_ERROR_FRAME_ID, buf, brickrl_msgs_error_pack(buf, &e, sizeof buf), 0);
    }
}

/* A consistent snapshot: the table is copied before the first frame goes. */
static int start_dump(brick_link *b, qu8 seq, qu32 now)
{
    struct brickrl_msgs_table_header_t h;
    qu8 *p = b->tp.tx_buf;
    qu16 i, crc;
    if (isotp_tx_busy(&b->tp))
        return ST(BUSY);
    h.version = PROTO_PROTOCOL_VERSION;
    h.seq = seq;
    h.format = PROTO_TABLE_FORMAT_INT8;
    h.n_states = TONY_STATES;
    h.n_actions = TONY_ACTIONS;
    h.steps = b->app->steps;
    h.flags = b->running;
    brickrl_msgs_table_header_pack(p, &h, BRICK_XFER_HEAD);
    for (i = 0; i < CELLS; i++)
        p[BRICK_XFER_HEAD + i] = (qu8)b->app->table[i];
    crc = crc16_update(CRC16_INIT, p, BRICK_XFER_HEAD + CELLS);
    p[BRICK_XFER_HEAD + CELLS] = (qu8)(crc >> 8);
    p[BRICK_XFER_HEAD + CELLS + 1] = (qu8)crc;
    return isotp_start(&b->tp, XFER_SIZE, now) ? QC_OK : ST(BUSY);
}

/* An upload lands in the ISO-TP buffer; the live table changes only after
 * every check has passed, in one copy between two control steps. */
static void finish_upload(brick_link *b)
{
    struct brickrl_msgs_table_header_t h;
    const qu8 *p = b->tp.rx_buf;
    qu16 n = b->tp.rx_len, i, crc;
    int status = QC_OK;
    h.seq = 0;
    if (n < BRICK_XFER_HEAD + 2 || brickrl_msgs_table_header_unpack(&h, p, n) != 0)
        status = ST(BAD_LENGTH);
    else if (h.version != PROTO_PROTOCOL_VERSION)
        status = ST(BAD_VERSION);
    else if (h.format != PROTO_TABLE_FORMAT_INT8)
        status = ST(BAD_FORMAT);
    else if (h.n_states != TONY_STATES || h.n_actions != TONY_ACTIONS)
        status = ST(BAD_SHAPE);
    else if (n != XFER_SIZE)
        status = ST(BAD_LENGTH);
    else {
        crc = crc16_update(CRC16_INIT, p, BRICK_XFER_HEAD + CELLS);
        if (p[n - 2] != (qu8)(crc >> 8) || p[n - 1] != (qu8)crc)
            status = ST(BAD_CRC);
    }
    if (status == QC_OK) {
        for (i = 0; i < CELLS; i++)
            b->app->table[i] = (qs8)p[BRICK_XFER_HEAD + i];
        qc_episode_start(&b->app->core); /* the old transition is not in this table */
    }
    ack(b, h.seq, PROTO_UPLOAD_CMD, status, 0);
}

int brick_control(brick_link *b, qu8 op, qu8 seq, qu32 now)
{
    switch (op) {
    case BRICKRL_MSGS_CONTROL_OP_START_CHOICE:
        b->running = 1;
        b->app->next_ms = now;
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
        return store_save(b->app, b->node);
    case BRICKRL_MSGS_CONTROL_OP_RESTORE_CHOICE:
        return store_restore(b->app, &b->node);
    case BRICKRL_MSGS_CONTROL_OP_DUMP_CHOICE:
        return start_dump(b, seq, now);
    default:
        return ST(BAD_OP);
    }
}

static int for_me(const brick_link *b, const proto_frame *f)
{
    return f->len >= 1 && (f->data[0] == b->node || f->data[0] == PROTO_BROADCAST_NODE);
}

static void command(brick_link *b, const proto_frame *f, qu32 now)
{
    qu8 cmd = (qu8)f->id, seq = f->len >= 2 ? f->data[1] : 0;
    int st = QC_OK;
    switch (f->id) {
    case BRICKRL_MSGS_PING_FRAME_ID: {
        struct brickrl_msgs_ping_t m;
        struct brickrl_msgs_pong_t r;
        qu8 buf[8];
        if (brickrl_msgs_ping_unpack(&m, f->data, f->len)) {
            st = ST(BAD_LENGTH);
            break;
        }
        r.node = b->node;
        r.seq = m.seq;
        r.protocol_version = PROTO_PROTOCOL_VERSION;
        r.firmware_version = PROTO_FIRMWARE_VERSION;
        r.n_states = TONY_STATES;
        r.n_actions = TONY_ACTIONS;
        r.running = b->running;
        r.host_version_seen = m.host_version;
        enqueue(b, BRICKRL_MSGS_PONG_FRAME_ID, buf, brickrl_msgs_pong_pack(buf, &r, sizeof buf), 0);
        return;
    }
    case BRICKRL_MSGS_CONTROL_FRAME_ID: {
        struct brickrl_msgs_control_t m;
        st = brickrl_msgs_control_unpack(&m, f->data, f->len) ? ST(BAD_LENGTH) : brick_control(b, m.op, seq, now);
        /* a dump under way is its own answer: no ack spends the link's time */
        if (st == QC_OK && m.op == BRICKRL_MSGS_CONTROL_OP_DUMP_CHOICE)
            return;
        break;
    }
    case BRICKRL_MSGS_SET_PARAMS_FRAME_ID: {
        struct brickrl_msgs_set_params_t m;
        qc_params p = b->app->core.p;
        if (brickrl_msgs_set_params_unpack(&m, f->data, f->len)) {
            st = ST(BAD_LENGTH);
            break;
        }
        p.algo = m.algo;
        p.rounding = m.rounding;
        p.alpha = m.alpha;
        p.gamma = m.gamma;
        p.epsilon = m.epsilon;
        st = qc_set_params(&b->app->core, &p);
        break;
    }
    case BRICKRL_MSGS_SET_SEED_FRAME_ID: {
        struct brickrl_msgs_set_seed_t m;
        qc_params p = b->app->core.p;
        if (brickrl_msgs_set_seed_unpack(&m, f->data, f->len)) {
            st = ST(BAD_LENGTH);
            break;
        }
        p.seed = m.seed;
        st = qc_set_params(&b->app->core, &p);
        break;
    }
    case BRICKRL_MSGS_SET_NODE_FRAME_ID: {
        struct brickrl_msgs_set_node_t m;
        if (brickrl_msgs_set_node_unpack(&m, f->data, f->len)) {
            st = ST(BAD_LENGTH);
        } else if (m.new_node > PROTO_MAX_NODE) {
            st = ST(BAD_NODE);
        } else {
            /* answered from the id the host addressed, then renamed */
            ack(b, seq, cmd, store_save(b->app, m.new_node), 0);
            b->node = m.new_node;
            set_isotp(b, b->tp.frame_len, b->tp.pad);
            return;
        }
        break;
    }
    default:
        st = ST(UNKNOWN_COMMAND);
    }
    ack(b, seq, cmd, st, 0);
}

void brick_rx(brick_link *b, const proto_frame *f, qu32 now)
{
    if (f->id == b->tp.rx_id) {
        int ev = isotp_on_frame(&b->tp, f, now);
        if (ev == ISOTP_RX_DONE)
            finish_upload(b);
        else if (ev == ISOTP_RX_ERROR)
            ack(b, 0, PROTO_UPLOAD_CMD, ST(BAD_LENGTH), 1);
        return;
    }
    /* Commands live below the brick's own ids; replies of other bricks
     * and other hosts' traffic are not ours to answer. */
    if (f->id >= BRICKRL_MSGS_ACK_FRAME_ID || f->id < BRICKRL_MSGS_PING_FRAME_ID || !for_me(b, f))
        return;
    command(b, f, now);
}

static void telemetry(brick_link *b)
{
    const tony_app *a = b->app;
    struct brickrl_msgs_telemetry_t t;
    qu8 buf[8];
    t.node = b->node;
    t.step = (a->steps - 1) & 0xFFFFFFUL;
    t.state = a->last_state;
    t.action = a->last_action;
    t.reward = a->last_reward;
    t.explored = a->last_explored;
    enqueue(b, BRICKRL_MSGS_TELEMETRY_FRAME_ID, buf, brickrl_msgs_telemetry_pack(buf, &t, sizeof buf),
            RESERVED);
    if (a->steps % 10 == 1) {
        struct brickrl_msgs_sensors_t s;
        s.node = b->node;
        s.light_left = a->last_sense.light_left;
        s.light_right = a->last_sense.light_right;
        s.front = a->last_sense.front;
        s.rear = a->last_sense.rear;
        s.motor_a = a->motor_a;
        s.motor_c = a->motor_c;
        enqueue(b, BRICKRL_MSGS_SENSORS_FRAME_ID, buf, brickrl_msgs_sensors_pack(buf, &s, sizeof buf),
                RESERVED);
    }
}

void brick_poll(brick_link *b, qu32 now)
{
    int ev = isotp_poll(&b->tp, now);
    if (ev == ISOTP_RX_ERROR || ev == ISOTP_TX_ERROR) {
        struct brickrl_msgs_error_t e;
        qu8 buf[8];
        e.node = b->node;
        e.code = ST(BAD_LENGTH);
        e.detail = (qu8)ev;
        enqueue(b, BRICKRL_MSGS_ERROR_FRAME_ID, buf, brickrl_msgs_error_pack(buf, &e, sizeof buf), 0);
    }
    if ((qs32)(now - b->next_status) >= 0) {
        struct brickrl_msgs_status_t s;
        qu8 buf[8];
        s.node = b->node;
        s.running = b->running;
        s.steps = b->app->steps;
        s.errors = b->errors;
        s.table_crc_ok = b->store_ok;
        enqueue(b, BRICKRL_MSGS_STATUS_FRAME_ID, buf, brickrl_msgs_status_pack(buf, &s, sizeof buf),
                RESERVED);
        b->next_status = now + PROTO_STATUS_PERIOD_MS;
    }
    if (b->running && (qs32)(now - b->app->next_ms) >= 0) {
        if (tony_app_step(b->app) == QC_OK)
            telemetry(b);
    }
}
