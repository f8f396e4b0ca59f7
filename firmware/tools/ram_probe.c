/* Compiled for size only: its bss is the RAM the learner needs on a target
 * (table, core, task and the loop's state). */
#include "tony_app.h"

tony_app ram_probe;
