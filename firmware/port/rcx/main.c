/* The Tony Tank learner as a brickOS program. */
#include <time.h>
#include <unistd.h>

#include "hal.h"
#include "tony_app.h"

static tony_app app;

int main(int argc, char **argv)
{
    qc_params p;
    (void)argc;
    (void)argv;
    hal_init();
    tony_app_default_params(&p, (qu32)get_system_up_time());
    if (tony_app_init(&app, &p, TONY_APP_TOLERANCE, TONY_APP_PERIOD_MS))
        return 1;
    while (!shutdown_requested())
        tony_app_step(&app);
    hal_drive(TONY_STOP, TONY_STOP);
    return 0;
}
