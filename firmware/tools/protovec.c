/* Protocol vectors through the brick's C code: framings both ways and the
 * generated message codecs. Lines in, lines out; the Python tests compare
 * them with protocol/vectors.json.
 *   frame ID HEX        -> stream HEX / lnp HEX / parsed-stream ID HEX / parsed-lnp ID HEX
 *   unpack NAME HEX     -> unpack NAME RC k=v ...   (any DBC message)
 *   pack NAME V V ... [size=N] -> pack HEX, or pack RC (any DBC message)
 *   feed HEX            -> raw bytes into both framings' parsers: parsed-* lines
 *   tp ID HEX           -> one frame into node 1's ISO-TP receiver (64-byte frames): tp EVENT LEN
 *   brick ID HEX        -> one frame into the whole brick: out ID HEX lines
 *   state               -> state CRC-of-table node running algo rounding alpha gamma epsilon
 * Built with ASan and UBSan, so the tests' random input exercises every
 * parser under the sanitizers. */
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "brick_link.h"
#include "crc16.h"
#include "brickrl_msgs_index.h"
#include "hal.h"
#include "hal_mem.h"
#include "isotp.h"
#include "lnp_frame.h"
#include "proto_consts.h"
#include "stream.h"

static unsigned char buf[512];

static int hex_in(const char *s, unsigned char *out, int cap)
{
    int n = 0;
    while (isxdigit((unsigned char)s[0]) && isxdigit((unsigned char)s[1]) && n < cap) {
        unsigned v;
        if (sscanf(s, "%2x", &v) != 1)
            break;
        out[n++] = (unsigned char)v;
        s += 2;
    }
    return n;
}

static void hex_out(const char *tag, const unsigned char *p, int n)
{
    int i;
    printf("%s ", tag);
    for (i = 0; i < n; i++)
        printf("%02x", p[i]);
    printf("\n");
}

static const char *tag;
static void parsed(void *ctx, const proto_frame *f)
{
    (void)ctx;
    printf("%s %u ", tag, (unsigned)f->id);
    hex_out("", f->data, f->len);
}

static void frame(char *args)
{
    proto_frame f;
    stream_rx s;
    lnp_rx l;
    unsigned char out[LNP_MAX + STREAM_MAX];
    qu8 n;
    char *rest;
    f.id = (qu16)strtoul(args, &rest, 0);
    while (*rest == ' ')
        rest++;
    f.len = (qu8)hex_in(rest, f.data, FRAME_MAX_DATA);
    n = stream_encode(&f, out);
    hex_out("stream", out, n);
    stream_rx_init(&s, parsed, 0);
    tag = "parsed-stream";
    stream_rx_feed(&s, out, n);
    n = lnp_encode(&f, out);
    hex_out("lnp", out, n);
    lnp_rx_init(&l, parsed, 0);
    tag = "parsed-lnp";
    lnp_rx_feed(&l, out, n);
}

static const msg_index_entry *find(const char *name)
{
    int i;
    for (i = 0; i < BRICKRL_MSGS_INDEX_N; i++)
        if (!strcmp(brickrl_msgs_index[i].name, name))
            return &brickrl_msgs_index[i];
    return 0;
}

/* A struct member through its layout entry: the test sees the values the
 * brick's code would read, whatever the member's width. */
static long get_member(const unsigned char *st, const msg_field *f, int sgn)
{
    const void *p = st + f->offset;
    switch (f->size) {
    case 1:
        return sgn ? (long)*(const qs8 *)p : (long)*(const qu8 *)p;
    case 2:
        return sgn ? (long)*(const qs16 *)p : (long)*(const qu16 *)p;
    default:
        return sgn ? (long)*(const qs32 *)p : (long)*(const qu32 *)p;
    }
}

static void set_member(unsigned char *st, const msg_field *f, unsigned long v)
{
    void *p = st + f->offset;
    switch (f->size) {
    case 1:
        *(qu8 *)p = (qu8)v;
        break;
    case 2:
        *(qu16 *)p = (qu16)v;
        break;
    default:
        *(qu32 *)p = (qu32)v;
    }
}

/* unpack NAME HEX -> unpack NAME RC k=v ... */
static void unpack(const char *name, char *hex)
{
    const msg_index_entry *e = find(name);
    qu32 st[16];
    int n = hex_in(hex, buf, sizeof buf), rc, i;
    if (!e) {
        printf("unpack %s none\n", name);
        return;
    }
    memset(st, 0xA5, sizeof st);
    rc = msg_unpack(e->layout, st, buf, (qu16)n);
    printf("unpack %s %d", name, rc);
    for (i = 0; !rc && i < e->layout->n_fields; i++)
        printf(" %s=%ld", e->signals[i], get_member((unsigned char *)st, &e->layout->fields[i], e->kinds[i] == 's'));
    printf("\n");
}

/* pack NAME V V ... [size=N] -> pack HEX, or pack RC when refused */
static void pack(const char *name, char *cur)
{
    const msg_index_entry *e = find(name);
    qu32 st[16];
    int i, n;
    unsigned long size = sizeof buf;
    char *eq;
    if (!e) {
        printf("pack %s none\n", name);
        return;
    }
    memset(st, 0, sizeof st);
    for (i = 0; i < e->layout->n_fields; i++)
        set_member((unsigned char *)st, &e->layout->fields[i], (unsigned long)strtoll(cur, &cur, 0));
    eq = strstr(cur, "size=");
    if (eq)
        size = strtoul(eq + 5, 0, 0);
    memset(buf, 0xA5, sizeof buf);
    n = msg_pack(e->layout, st, buf, (qu16)size);
    if (n < 0)
        printf("pack %d\n", n);
    else
        hex_out("pack", buf, n);
}

static stream_rx fs;
static lnp_rx fl;
static isotp_link tp;
static tony_app app;
static brick_link brick;

static int tp_out(void *ctx, const proto_frame *f)
{
    (void)ctx;
    printf("tp-out %u ", (unsigned)f->id);
    hex_out("", f->data, f->len);
    return 1;
}

static void feed(char *hex)
{
    int n = hex_in(hex, buf, sizeof buf);
    tag = "parsed-stream";
    stream_rx_feed(&fs, buf, (qu16)n);
    tag = "parsed-lnp";
    lnp_rx_feed(&fl, buf, (qu16)n);
}

static void one_frame(char *args, int to_brick)
{
    proto_frame f, out;
    char *rest;
    unsigned long id = strtoul(args, &rest, 0);
    f.id = (qu16)(id & FRAME_MAX_ID);
    f.len = (qu8)hex_in(rest + (*rest == ' '), f.data, FRAME_MAX_DATA);
    if (!to_brick) {
        int ev = isotp_on_frame(&tp, &f, 0);
        printf("tp %d %u\n", ev, (unsigned)tp.rx_len);
        return;
    }
    brick_rx(&brick, &f, hal_now_ms());
    brick_poll(&brick, hal_now_ms());
    while (brick_tx(&brick, &out)) {
        printf("out %u ", (unsigned)out.id);
        hex_out("", out.data, out.len);
    }
}

int main(void)
{
    qc_params p;
    stream_rx_init(&fs, parsed, 0);
    lnp_rx_init(&fl, parsed, 0);
    isotp_init(&tp, PROTO_ISO_TP_TO_BRICK_BASE + 1, PROTO_ISO_TP_TO_HOST_BASE + 1, 64, 0, tp_out, 0);
    hal_init();
    tony_app_default_params(&p, 1);
    tony_app_init(&app, &p, TONY_APP_TOLERANCE, TONY_APP_PERIOD_MS);
    brick_init(&brick, &app, 1, 64, 0, 0);
    static char line[1024];
    while (fgets(line, sizeof line, stdin)) {
        char cmd[16], name[32];
        int used = 0;
        name[0] = 0;
        if (sscanf(line, "%15s %31s %n", cmd, name, &used) < 1)
            continue;
        if (!strcmp(cmd, "frame"))
            frame(line + 6);
        else if (!strcmp(cmd, "unpack"))
            unpack(name, line + used);
        else if (!strcmp(cmd, "pack"))
            pack(name, line + used);
        else if (!strcmp(cmd, "feed"))
            feed(line + 5);
        else if (!strcmp(cmd, "tp"))
            one_frame(line + 3, 0);
        else if (!strcmp(cmd, "brick"))
            one_frame(line + 6, 1);
        else if (!strcmp(cmd, "state"))
            printf("state %04x %u %u %u %u %u %u %u\n",
                   (unsigned)crc16_update(CRC16_INIT, (const qu8 *)app.table, sizeof app.table),
                   (unsigned)brick.node, (unsigned)brick.running, (unsigned)app.core.p.algo,
                   (unsigned)app.core.p.rounding, (unsigned)app.core.p.alpha, (unsigned)app.core.p.gamma,
                   (unsigned)app.core.p.epsilon);
    }
    return 0;
}
