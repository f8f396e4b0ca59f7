/* Golden-trace runner: the application loop fed with recorded sensor
 * readings, one "LEFT RIGHT FRONT REAR" line per control step.
 * Usage: tony_trace [SEED] < readings; prints the trace and the table. */
#include <stdio.h>
#include <stdlib.h>

#include "crc16.h"
#include "hal.h"
#include "hal_stdio.h"
#include "tony_app.h"

static tony_app app;

int main(int argc, char **argv)
{
    char line[128];
    qc_params p;
    qu16 i, n;
    tony_app_default_params(&p, argc > 1 ? (qu32)strtoul(argv[1], 0, 0) : 1);
    hal_init();
    if (tony_app_init(&app, &p, TONY_APP_TOLERANCE, TONY_APP_PERIOD_MS))
        return 2;
    while (fgets(line, sizeof line, stdin)) {
        unsigned l, r, f, b;
        tony_sense in;
        if (sscanf(line, "%u %u %u %u", &l, &r, &f, &b) != 4)
            continue;
        in.light_left = (qu8)(l > 100 ? 100 : l);
        in.light_right = (qu8)(r > 100 ? 100 : r);
        in.front = (qu8)(f != 0);
        in.rear = (qu8)(b != 0);
        hal_stdio_set(&in);
        if (tony_app_step(&app))
            return 3;
        hal_wait_until(app.next_ms);
    }
    n = (qu16)((qu16)app.core.n_states * app.core.n_actions); /* the task's table */
    printf("table %04x ", (unsigned)crc16_update(CRC16_INIT, (const qu8 *)app.table, n));
    for (i = 0; i < n; i++)
        printf("%02x", (unsigned)(qu8)app.table[i]);
    printf("\n");
    return 0;
}
