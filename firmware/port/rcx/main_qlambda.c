/* The Tony Tank learner with Watkins's Q(lambda) (tony_trace_app.h) as a
 * brickOS program beside the Tony Tank program (main.c): it learns from an
 * empty table as soon as RUN starts it, one control step every 100 ms,
 * and shows the step on the LCD as the Tony program does. It carries no IR
 * link and no persistent store: the protocol speaks the one-step core's
 * parameters only (docs/learners.md, "Traces"). */
#include <time.h>
#include <unistd.h>

#include "hal.h"
#include "rcx_port.h"
#include "tony_app.h"
#include "tony_trace_app.h"

static tony_trace_app app;

qu8 rcx_greedy(void)
{
    return 0; /* always learning */
}

/* The HAL's wait, here rather than in hal_rcx.c: tonyq, which links that
 * too, never waits (brick_poll steps when the time has come). */
void hal_wait_until(qu32 t)
{
    qu32 now = (qu32)get_system_up_time();
    if (t > now)
        msleep((unsigned int)(t - now));
}

int main(int argc, char **argv)
{
    qt_params p;
    (void)argc;
    (void)argv;
    hal_init();
    tony_trace_default_params(&p, (qu32)get_system_up_time());
    if (tony_trace_init(&app, &p, TONY_APP_TOLERANCE, TONY_APP_PERIOD_MS))
        return 1;
    while (!shutdown_requested()) {
        if (tony_trace_step(&app))
            return 1;
        hal_wait_until(app.next_ms);
    }
    hal_drive(TONY_STOP, TONY_STOP);
    return 0;
}
