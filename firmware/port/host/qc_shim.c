/* Exported sizes so the Python binding (host/brickrl/corelib.py) can check
 * its view of the structs against the C compiler's. */
#include "qcore.h"
#include "tony.h"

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
