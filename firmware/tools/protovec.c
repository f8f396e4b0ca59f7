/* Protocol vectors through the brick's C code: framings both ways and the
 * whole brick. Lines in, lines out; the Python tests compare
 * them with protocol/vectors.json.
 *   frame ID HEX        -> stream HEX / lnp HEX / parsed-stream ID HEX / parsed-lnp ID HEX
 *   feed HEX            -> raw bytes into both framings' parsers: parsed-* lines
 *   sfeed HEX / lfeed HEX -> the same, into the stream or the LNP parser only
 *   counts              -> counts STREAM_BAD STREAM_JUNK LNP_BAD LNP_JUNK
 *   idle                -> the line went quiet: both parsers' idle
 *   reset               -> both parsers as new
 *   payload HEX         -> the RCX's LNP payload decoder: payload ID HEX, or payload rejected
 *   tp ID HEX           -> one frame into node 1's ISO-TP receiver (64-byte frames): tp EVENT LEN
 *   brick ID HEX        -> one frame into the whole brick: out ID HEX lines
 *   state               -> state CRC-of-table node running algo rounding alpha gamma epsilon task greedy n_states
 * Built with ASan and UBSan, so the tests' random input exercises every
 * parser under the sanitizers. */
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "brick_link.h"
#include "crc16.h"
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

/* which: 1 stream, 2 LNP, 3 both */
static void feed(char *hex, int which)
{
    int n = hex_in(hex, buf, sizeof buf);
    tag = "parsed-stream";
    if (which & 1)
        stream_rx_feed(&fs, buf, (qu16)n);
    tag = "parsed-lnp";
    if (which & 2)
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
    brick_rx(&brick, &f);
    brick_poll(&brick);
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
    brick_init(&brick, &app, 1, 64, 0);
    static char line[1024];
    while (fgets(line, sizeof line, stdin)) {
        char cmd[16];
        if (sscanf(line, "%15s", cmd) < 1)
            continue;
        if (!strcmp(cmd, "frame"))
            frame(line + 6);
        else if (!strcmp(cmd, "payload")) {
            proto_frame f;
            int n = hex_in(line + 8, buf, sizeof buf);
            if (n <= 255 && lnp_payload_decode(buf, (qu8)n, &f)) {
                printf("payload %u ", (unsigned)f.id);
                hex_out("", f.data, f.len);
            } else {
                printf("payload rejected\n");
            }
        } else if (!strcmp(cmd, "feed"))
            feed(line + 5, 3);
        else if (!strcmp(cmd, "sfeed"))
            feed(line + 6, 1);
        else if (!strcmp(cmd, "lfeed"))
            feed(line + 6, 2);
        else if (!strcmp(cmd, "counts"))
            printf("counts %u %u %u %u\n", (unsigned)fs.bad, (unsigned)fs.junk, (unsigned)fl.h.bad,
                   (unsigned)fl.h.junk);
        else if (!strcmp(cmd, "idle")) {
            tag = "parsed-stream";
            stream_rx_idle(&fs);
            tag = "parsed-lnp";
            lnp_rx_idle(&fl);
        } else if (!strcmp(cmd, "reset")) {
            stream_rx_init(&fs, parsed, 0);
            lnp_rx_init(&fl, parsed, 0);
        }
        else if (!strcmp(cmd, "tp"))
            one_frame(line + 3, 0);
        else if (!strcmp(cmd, "brick"))
            one_frame(line + 6, 1);
        else if (!strcmp(cmd, "state"))
            printf("state %04x %u %u %u %u %u %u %u %u %u %u\n",
                   (unsigned)crc16_update(CRC16_INIT, (const qu8 *)app.table, sizeof app.table),
                   (unsigned)brick.node, (unsigned)brick.running, (unsigned)app.core.p.algo,
                   (unsigned)app.core.p.rounding, (unsigned)app.core.p.alpha, (unsigned)app.core.p.gamma,
                   (unsigned)app.core.p.epsilon, (unsigned)app.task_id, (unsigned)app.greedy,
                   (unsigned)app.core.n_states);
    }
    return 0;
}
