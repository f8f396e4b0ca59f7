/* Exported sizes so the Python binding (host/brickrl/corelib.py) can check
 * its view of the structs against the C compiler's. */
#include "qcore.h"
#include "seek.h" /* and tony.h */

/* The observe macros as functions, for ctypes (host/brickrl/core/corelib.py). */
#undef tony_observe
#undef seek_observe
qu8 tony_observe(tony_task *t, const tony_sense *in, qs8 *reward);
qu8 seek_observe(tony_task *t, const tony_sense *in, qs8 *reward);
qu8 tony_observe(tony_task *t, const tony_sense *in, qs8 *reward)
{
    return tony_task_observe(t, in, reward, TONY_TASK_TONY);
}
qu8 seek_observe(tony_task *t, const tony_sense *in, qs8 *reward)
{
    return tony_task_observe(t, in, reward, TONY_TASK_SEEK);
}

unsigned qc_core_size(void)
{
    return (unsigned)sizeof(qc_core);
}

unsigned qc_params_size(void)
{
    return (unsigned)sizeof(qc_params);
}

unsigned tony_task_size(void)
{
    return (unsigned)sizeof(tony_task);
}
