#include <string.h>
#include <stddef.h> /* after string.h: brickOS's mem.h defines NULL unguarded */

#include "store.h"
#include "msg_bytes.h"
#include "crc16.h"
#include "hal.h"

#define CELLS TONY_APP_CELLS
/* blob: magic, version, node, the five parameter bytes, the seed (4,
 * little-endian), task, mode, the table buffer, CRC-16 (big-endian) */
#define AT_SEED 8
#define AT_TASK 12
#define AT_MODE 13
typedef char head_is_whole[(AT_MODE + 1 == STORE_HEAD) ? 1 : -1];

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
    msg_put(blob + AT_SEED, p->seed, 4);
    blob[AT_TASK] = app->task_id;
    blob[AT_MODE] = app->greedy;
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
    p.seed = msg_get(blob + AT_SEED, 4);
    if (blob[AT_MODE] > 1)
        return QC_E_PARAM;
    err = tony_app_set(app, &p, blob[AT_TASK]); /* checks all before it changes any */
    if (err)
        return err;
    memcpy(app->table, blob + STORE_HEAD, CELLS);
    qc_episode_start(&app->core); /* the last transition is not in this table */
    app->greedy = blob[AT_MODE];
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
