#include <string.h>
#include <stddef.h> /* after string.h: brickOS's mem.h defines NULL unguarded */

#include "store.h"
#include "msg_bytes.h"
#include "crc16.h"
#include "hal.h"

#define CELLS (TONY_STATES * TONY_ACTIONS)

typedef char store_fits_every_port[(STORE_SIZE <= HAL_STORE_MAX) ? 1 : -1];
/* The five parameter bytes travel as one block: algo, rounding, alpha,
 * gamma, epsilon, in this order and unpadded (checked here). */
#define PARAMS 5
typedef char params_are_a_block[(offsetof(qc_params, algo) == 0 &&
                                 offsetof(qc_params, epsilon) == PARAMS - 1) ? 1 : -1];

void store_pack(const tony_app *app, qu8 node, qu8 *blob)
{
    const qc_params *p = &app->core.p;
    blob[0] = STORE_MAGIC;
    blob[1] = STORE_VERSION;
    blob[2] = node;
    memcpy(blob + 3, p, PARAMS);
    msg_put(blob + 8, p->seed, 4);
    memcpy(blob + STORE_HEAD, app->table, CELLS);
    crc16_append(blob, STORE_HEAD + CELLS);
}

int store_check(const qu8 *blob)
{
    if (!crc16_matches(blob, STORE_HEAD + CELLS))
        return (int)BRICKRL_MSGS_ACK_STATUS_BAD_CRC_CHOICE;
    if (blob[0] != STORE_MAGIC || blob[1] != STORE_VERSION)
        return (int)BRICKRL_MSGS_ACK_STATUS_BAD_VERSION_CHOICE;
    return QC_OK;
}

int store_apply(tony_app *app, const qu8 *blob, qu8 *node)
{
    qc_params p;
    int err = store_check(blob);
    if (err)
        return err;
    memcpy(&p, blob + 3, PARAMS);
    p.seed = msg_get(blob + 8, 4);
    err = qc_set_params(&app->core, &p);
    if (err)
        return err;
    memcpy(app->table, blob + STORE_HEAD, CELLS);
    *node = blob[2];
    return QC_OK;
}

/* Static, not on the stack: brickOS gives a task a small stack. */
static qu8 blob[STORE_SIZE];

int store_save(const tony_app *app, qu8 node)
{
    store_pack(app, node, blob);
    return hal_store_write(blob, STORE_SIZE) ? (int)BRICKRL_MSGS_ACK_STATUS_STORE_CORRUPT_CHOICE : QC_OK;
}

int store_restore(tony_app *app, qu8 *node)
{
    if (hal_store_read(blob, STORE_SIZE))
        return (int)BRICKRL_MSGS_ACK_STATUS_STORE_CORRUPT_CHOICE;
    return store_apply(app, blob, node);
}
