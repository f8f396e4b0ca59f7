/* One emulated brick behind a flat C API, for the Python tests (ctypes):
 * frames in and out directly, or as byte streams in either framing. */
#include "brick_link.h"
#include <string.h>

#include "entropy.h"
#include "hal.h"
#include "hal_mem.h"
#include "lnp_frame.h"
#include "stream.h"

/* Pairing's entropy: the bytes a test gives first (shared vectors), then
 * the kernel's; and the code the brick shows (PAIR_CODE_NONE: none). */
static qu8 given[128];
static unsigned given_n, given_at;
static qu32 shown = PAIR_CODE_NONE;
static void shim_entropy(qu8 *out, qu16 n)
{
    while (n && given_at < given_n) {
        *out++ = given[given_at++];
        n--;
    }
    if (n)
        host_entropy(out, n);
}
static void shim_show(qu32 code) { shown = code; }

static tony_app app;
static brick_link link;
static stream_rx srx;
static lnp_rx lrx;

static void to_brick(void *ctx, const proto_frame *f)
{
    (void)ctx;
    brick_rx(&link, f);
}

int bs_init(unsigned node, unsigned frame_len, unsigned pad, unsigned seed)
{
    qc_params p;
    hal_init();
    tony_app_default_params(&p, seed);
    if (tony_app_init(&app, &p, TONY_APP_TOLERANCE, TONY_APP_PERIOD_MS))
        return -1;
    brick_init(&link, &app, (qu8)node, (qu8)frame_len, (qu8)pad);
    link.entropy = shim_entropy;
    link.show_code = shim_show;
    shown = PAIR_CODE_NONE;
    given_n = given_at = 0;
    stream_rx_init(&srx, to_brick, 0);
    lnp_rx_init(&lrx, to_brick, 0);
    return link.store_ok;
}

void bs_set_time(unsigned long ms) { hal_mem_set_time((qu32)ms); }

void bs_set_sense(unsigned l, unsigned r, unsigned f, unsigned b)
{
    tony_sense s;
    s.light_left = (qu8)l;
    s.light_right = (qu8)r;
    s.front = (qu8)f;
    s.rear = (qu8)b;
    hal_mem_set_sense(&s);
}

void bs_poll(void) { brick_poll(&link); }

/* Telemetry every n control steps (0: none); the DBC's rate until set. */
void bs_set_telemetry_every(unsigned n) { link.tele_every = (qu8)n; }
/* The reply ring's size, and the slots a transfer's data frames leave free. */
unsigned bs_txq_size(void) { return BRICK_TXQ; }
unsigned bs_tx_spare(void) { return BRICK_TX_SPARE; }

void bs_rx_frame(unsigned id, const unsigned char *data, unsigned len)
{
    proto_frame f;
    unsigned i;
    if (len > FRAME_MAX_DATA)
        return; /* no transport delivers more; refusing keeps f in bounds */
    f.id = (qu16)id;
    f.len = (qu8)len;
    for (i = 0; i < len; i++)
        f.data[i] = data[i];
    brick_rx(&link, &f);
}

/* Returns the frame's length, or -1 when nothing is queued. */
int bs_tx_frame(unsigned *id, unsigned char *data)
{
    proto_frame f;
    qu8 i;
    if (!brick_tx(&link, &f))
        return -1;
    *id = f.id;
    for (i = 0; i < f.len; i++)
        data[i] = f.data[i];
    return f.len;
}

void bs_stream_feed(const unsigned char *data, unsigned len) { stream_rx_feed(&srx, data, (qu16)len); }
void bs_lnp_feed(const unsigned char *data, unsigned len) { lnp_rx_feed(&lrx, data, (qu16)len); }
/* The line went quiet: both parsers end what they hold. */
void bs_idle(void)
{
    stream_rx_idle(&srx);
    lnp_rx_idle(&lrx);
}

/* Everything queued, encoded; returns bytes written (whole frames only). */
unsigned bs_take(unsigned char *out, unsigned cap, int lnp)
{
    unsigned n = 0;
    proto_frame f;
    while (cap - n >= LNP_MAX && brick_tx(&link, &f))
        n += lnp ? lnp_encode(&f, out + n) : stream_encode(&f, out + n);
    return n;
}

/* Bytes in the live table: the current task's n_states x n_actions. */
unsigned bs_table_size(void) { return (unsigned)app.core.n_states * app.core.n_actions; }

void bs_table(unsigned char *out)
{
    unsigned i;
    for (i = 0; i < bs_table_size(); i++)
        out[i] = (unsigned char)app.table[i];
}

/* The live table's cells past the current shape (0 while all is well). */
unsigned bs_table_tail_nonzero(void)
{
    unsigned i, n = 0;
    for (i = bs_table_size(); i < sizeof app.table; i++)
        n += app.table[i] != 0;
    return n;
}

unsigned bs_task(void) { return app.task_id; }
unsigned bs_greedy(void) { return app.greedy; }

unsigned long bs_steps(void) { return app.steps; }
unsigned bs_node(void) { return link.node; }
unsigned bs_running(void) { return link.running; }
unsigned bs_params(unsigned char *out)
{
    out[0] = app.core.p.algo;
    out[1] = app.core.p.rounding;
    out[2] = app.core.p.alpha;
    out[3] = app.core.p.gamma;
    out[4] = app.core.p.epsilon;
    return 5;
}

/* Forget the persistent store: the next bs_init starts like a new brick. */
void bs_store_clear(void) { hal_mem_store_set_len(0); }

/* Put bytes in the persistent store, as a brick's memory (or the
 * emulator's --store file) might hold them; the next bs_init reads them. */
int bs_store_load(const unsigned char *data, unsigned len)
{
    return len > 0xFFFFu ? -1 : hal_store_write(data, (qu16)len);
}

unsigned char *bs_store(unsigned *len)
{
    qu16 l;
    qu8 *p = hal_mem_store(&l);
    *len = l;
    return p;
}

/* The key built into the program (the emulator's --key): taken when the
 * store holds no pairing, as brick_init left it. */
void bs_builtin_key(const unsigned char *key)
{
    if (!link.auth.paired)
        brick_pair(&link, key);
}
/* A hand on the brick: Pair is taken while open. */
void bs_set_pair_open(unsigned open) { brick_pair_open(&link, (qu8)(open != 0)); }

void bs_give_entropy(const unsigned char *bytes, unsigned n)
{
    given_n = n < sizeof given ? n : (unsigned)sizeof given;
    memcpy(given, bytes, given_n);
    given_at = 0;
}
unsigned long bs_pair_code(void) { return shown; }
unsigned bs_paired(void) { return link.auth.paired; }
/* The highest host counter taken, and the brick's own last one. */
unsigned long bs_rx_counter(void) { return link.auth.rx; }
unsigned long bs_tx_counter(void) { return link.auth.tx; }
unsigned bs_errors(void) { return link.errors; }
