/* Compiled for size only: its bss is the RAM the learner needs on a target
 * (table, core, task and the loop's state). */
#include "tony_app.h"

static tony_app ram_probe;

tony_app *ram_probe_get(void)
{
    return &ram_probe;
}
