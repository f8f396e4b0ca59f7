/* The seeker's sensor side lives in tony.c's tony_task_observe: one
 * function with a task switch costs 42 bytes over tony's own on the H8/300
 * (and this wrapper 14), a second copy 182 (measured), and firmware/core
 * has 2 KB. */
#include "seek.h"

qu8 seek_observe(tony_task *t, const tony_sense *in, qs8 *reward)
{
    return tony_task_observe(t, in, reward, TONY_TASK_SEEK);
}
