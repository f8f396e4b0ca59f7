#include <string.h>
#include <stddef.h> /* after string.h: brickOS's mem.h defines NULL unguarded */

#include "store.h"
#include "msg_bytes.h"
#include "crc16.h"
#include "hal.h"

#define CELLS TONY_APP_CELLS
/* blob: magic, version, node, the five parameter bytes, the seed (4,
 * little-endian), task, mode, paired, the key (16), the host and brick
 * counter floors (4 each, little-endian), the table buffer, CRC-16
 * (big-endian) */
#define AT_SEED 8
#define AT_TASK 12
#define AT_MODE 13
#define AT_PAIRED 14
#define AT_KEY 15
#define AT_RX_FLOOR (AT_KEY + MAC_KEY_BYTES)
#define AT_TX_FLOOR (AT_RX_FLOOR + 4)
typedef char head_is_whole[(AT_TX_FLOOR + 4 == STORE_HEAD) ? 1 : -1];

typedef char store_fits_every_port[(STORE_SIZE <= HAL_STORE_MAX) ? 1 : -1];
/* The five parameter bytes travel as one block: algo, rounding, alpha,
 * gamma, epsilon, in this order and unpadded (checked here). */
#define PARAMS 5
typedef char params_are_a_block[(offsetof(qc_params, algo) == 0 &&
                                 offsetof(qc_params, epsilon) == PARAMS - 1) ? 1 : -1];

/* The counters, then their floors, in the blob's order (rx, tx): the two
 * floors go in and out in one loop. */
typedef char counters_then_floors[(offsetof(brick_auth, tx) == offsetof(brick_auth, rx) + 4 &&
                                   offsetof(brick_auth, rx_floor) == offsetof(brick_auth, rx) + 8 &&
                                   offsetof(brick_auth, tx_floor) == offsetof(brick_auth, rx) + 12 &&
                                   AT_TX_FLOOR == AT_RX_FLOOR + 4) ? 1 : -1];

/* An unpaired brick's auth is all zeros (brick_init): packed as it is. */
static void pack_auth(const brick_auth *a, qu8 *blob)
{
    const qu32 *floors = &a->rx_floor; /* rx_floor, then tx_floor */
    qu8 *q = blob + AT_RX_FLOOR, i;
    blob[AT_PAIRED] = a->paired;
    memcpy(blob + AT_KEY, a->key.k, MAC_KEY_BYTES);
    for (i = 2; i; i--, q += 4)
        msg_put(q, *floors++, 4);
}

void store_pack(const tony_app *app, qu8 node, const brick_auth *auth, qu8 *blob)
{
    const qc_params *p = &app->core.p;
    blob[0] = STORE_MAGIC;
    blob[1] = STORE_VERSION;
    blob[2] = node;
    memcpy(blob + 3, p, PARAMS);
    msg_put(blob + AT_SEED, p->seed, 4);
    blob[AT_TASK] = app->task_id;
    blob[AT_MODE] = app->greedy;
    pack_auth(auth, blob);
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

int store_apply(tony_app *app, const qu8 *blob, qu8 *node, brick_auth *auth)
{
    qc_params p;
    int err = store_check(blob);
    if (err)
        return err;
    memcpy(&p, blob + 3, PARAMS);
    p.seed = msg_get(blob + AT_SEED, 4);
    if ((blob[AT_MODE] | blob[AT_PAIRED]) > 1) /* either over 1 */
        return QC_E_PARAM;
    err = tony_app_set(app, &p, blob[AT_TASK]); /* checks all before it changes any */
    if (err)
        return err;
    memcpy(app->table, blob + STORE_HEAD, CELLS);
    qc_episode_start(&app->core); /* the last transition is not in this table */
    app->greedy = blob[AT_MODE];
    *node = blob[2];
    if (auth && blob[AT_PAIRED]) { /* counters start where no used one reaches */
        qu32 *c = &auth->rx; /* rx, then tx; each one's floor two after it */
        const qu8 *q = blob + AT_RX_FLOOR;
        qu8 i;
        mac_key_setup(&auth->key, blob + AT_KEY);
        for (i = 2; i; i--, c++, q += 4)
            c[0] = c[2] = msg_get(q, 4);
        auth->paired = 1;
    }
    return QC_OK;
}

/* The blob is packed where it persists (hal.h): no 689-byte copy in RAM. */
#define CORRUPT ((int)BRICKRL_MSGS_ACK_STATUS_STORE_CORRUPT_CHOICE)

int store_save(const tony_app *app, qu8 node, const brick_auth *auth)
{
    store_pack(app, node, auth, hal_store_begin());
    return hal_store_end(STORE_SIZE) ? CORRUPT : QC_OK;
}

/* The stored blob, or 0 unless one of the right size is stored. */
static const qu8 *stored(void)
{
    qu16 n;
    const qu8 *blob = hal_store_get(&n);
    return n == STORE_SIZE ? blob : 0;
}

int store_restore(tony_app *app, qu8 *node, brick_auth *auth)
{
    const qu8 *blob = stored();
    return blob ? store_apply(app, blob, node, auth) : CORRUPT;
}

int store_keep_auth(const tony_app *app, qu8 node, const brick_auth *auth)
{
    const qu8 *old = stored();
    qu8 *blob;
    if (!old || store_check(old))
        return store_save(app, node, auth);
    blob = hal_store_begin(); /* the same bytes: the pairing patched in */
    pack_auth(auth, blob);
    crc16_append(blob, STORE_HEAD + CELLS);
    return hal_store_end(STORE_SIZE) ? CORRUPT : QC_OK;
}
