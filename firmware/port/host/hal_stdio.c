/* HAL over stdio with a deterministic clock: sensor readings come from the
 * caller (hal_stdio_set), each step prints a trace line, time only moves
 * when the loop waits. The ARM build runs this same file over semihosting. */
#include <stdio.h>

#include "hal.h"
#include "hal_stdio.h"

static tony_sense current;
static qu32 clock_ms;

void hal_stdio_set(const tony_sense *in)
{
    current = *in;
}

void hal_init(void)
{
    clock_ms = 0;
}

void hal_sense(tony_sense *out)
{
    *out = current;
}

void hal_drive(qu8 mode_a, qu8 mode_c)
{
    (void)mode_a; /* the trace shows the action; nothing here moves */
    (void)mode_c;
}

qu32 hal_now_ms(void)
{
    return clock_ms;
}

void hal_wait_until(qu32 t)
{
    if (t > clock_ms)
        clock_ms = t;
}

void hal_show(qu32 step, qu8 state, qu8 action, qs8 reward, qu8 explored)
{
    printf("step %lu t %lu state %u action %u reward %d %s\n",
           (unsigned long)step, (unsigned long)clock_ms, (unsigned)state,
           (unsigned)action, (int)reward, explored ? "explore" : "greedy");
}
