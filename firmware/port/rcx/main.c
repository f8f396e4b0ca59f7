/* The Tony Tank learner as a brickOS program: learns (or, in greedy mode,
 * acts on its table) as soon as RUN starts it, from what it saved last
 * time, steered over IR and by its buttons (rcx_buttons.h), and saves its
 * table, task and mode when stopped (brickOS asks a program to stop, then
 * waits). */
#include <conio.h>
#include <dkey.h>
#include <time.h>
#include <unistd.h>

#include "brick_link.h"
#include "brickrl_msgs.h"
#include "hal.h"
#include "link_rcx.h"
#include "rcx_buttons.h"
#include "rcx_port.h"

#define OP(name) BRICKRL_MSGS_CONTROL_OP_##name##_CHOICE

typedef char two_views[(RCX_VIEWS == 2) ? 1 : -1]; /* VIEW toggles */
typedef char keys_are_brickos_keys[(RCX_KEY_VIEW == KEY_VIEW && RCX_KEY_PRGM == KEY_PRGM) ? 1 : -1];

static tony_app app;
static brick_link link;
static rcx_buttons buttons;
/* The frame in and out of the loop: here rather than on main's stack,
 * which brickOS allocates four thirds of the deepest call path for. */
static proto_frame f;

/* What the host's Control could ask, asked by the buttons. */
static void control(qu8 op)
{
    brick_control(&link, op, 0);
}

qu8 rcx_greedy(void)
{
    return app.greedy;
}

static void on_buttons(void)
{
    qu8 ev = rcx_buttons_poll(&buttons, (qu8)dkey, (qu16)hal_now_ms());
    if (ev & RCX_EV_PAUSE) {
        control(link.running ? OP(STOP) : OP(START));
        link.next_status = (qu16)hal_now_ms(); /* a host watching is told at once, not in 2 s */
        if (!link.running)
            control(OP(SAVE));
    }
    if (ev & RCX_EV_VIEW)
        rcx_view ^= 1; /* RCX_VIEWS is 2 */
    if (ev & RCX_EV_RESET) {
        control(OP(RESET_TABLE));
        control(OP(SAVE));
    }
    if (ev & RCX_EV_GREEDY) {
        control(app.greedy ? OP(LEARN) : OP(GREEDY));
        /* named while it runs (each step redraws); paused, PAUS stays and
         * the circle alone tells */
        rcx_note = link.running ? RCX_NOTE_REDRAWS : 0;
    }
    if (ev)
        rcx_redraw(link.running);
}

int main(int argc, char **argv)
{
    qc_params p;
    (void)argc;
    (void)argv;
    hal_init();
    tony_app_default_params(&p, (qu32)get_system_up_time());
    if (tony_app_init(&app, &p, TONY_APP_TOLERANCE, TONY_APP_PERIOD_MS))
        return 1;
    /* 64-byte frames: fewer LNP packets, so fewer echo turnarounds on IR. */
    brick_init(&link, &app, 1, 64, 0);
#ifdef BRICK_KEY
    {
        /* the pairing key, built in at flash time (firmware/Makefile
         * RCX_KEY_FILE): the store's own pairing, when it has one, wins.
         * After a marker, so that `brickrl flash` can tell a keyed program
         * and its key from the .lx (host/brickrl/flash_checks.py). */
        static const qu8 key[8 + MAC_KEY_BYTES] = {'b', 'r', 'k', 'r', 'l', 'K', 'E', 'Y', BRICK_KEY};
        if (!link.auth.paired)
            brick_pair(&link, key + 8);
    }
#endif
    if (link_rcx_init())
        return 1;
    rcx_buttons_init(&buttons, (qu8)dkey);
    control(OP(START));
    while (!shutdown_requested()) {
        on_buttons();
        while (link_rcx_recv(&f))
            brick_rx(&link, &f);
        brick_poll(&link); /* the step, when due: never waits for the link */
        /* One frame to the sender task when it is idle: it writes it while
         * this loop goes on (link_rcx.c). */
        if (link_rcx_ready() && brick_tx(&link, &f))
            link_rcx_send(&f);
        msleep(2);
    }
    link_rcx_close();
    control(OP(STOP));
    control(OP(SAVE));
    return 0;
}
