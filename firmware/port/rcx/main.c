/* The Tony Tank learner as a brickOS program, steered over IR. */
#include <time.h>
#include <unistd.h>

#include "brick_link.h"
#include "hal.h"
#include "link_rcx.h"

static tony_app app;
static brick_link link;

int main(int argc, char **argv)
{
    qc_params p;
    proto_frame f;
    (void)argc;
    (void)argv;
    hal_init();
    tony_app_default_params(&p, (qu32)get_system_up_time());
    if (tony_app_init(&app, &p, TONY_APP_TOLERANCE, TONY_APP_PERIOD_MS))
        return 1;
    /* 64-byte frames: fewer LNP packets, so fewer echo turnarounds on IR. */
    brick_init(&link, &app, 1, 64, 0, hal_now_ms());
    link_rcx_init();
    while (!shutdown_requested()) {
        while (link_rcx_recv(&f))
            brick_rx(&link, &f, hal_now_ms());
        brick_poll(&link, hal_now_ms());
        while (brick_tx(&link, &f))
            link_rcx_send(&f);
        msleep(2);
    }
    hal_drive(TONY_STOP, TONY_STOP);
    return 0;
}
