/* What the brick keeps in persistent memory: node id, parameters and the
 * table, under a CRC. A blob that fails its check is never used. */
#ifndef STORE_H
#define STORE_H

#include "tony_app.h"

#define STORE_MAGIC 0x51 /* 'Q' */
#define STORE_VERSION 1
#define STORE_HEAD 12
#define STORE_SIZE (STORE_HEAD + TONY_STATES * TONY_ACTIONS + 2)

/* Serialise into blob (STORE_SIZE bytes). */
void store_pack(const tony_app *app, qu8 node, qu8 *blob);
/* Check a blob: QC_OK, or the protocol's bad_crc / bad_version code. */
int store_check(const qu8 *blob);
/* Apply a checked blob: table, parameters, node. */
int store_apply(tony_app *app, const qu8 *blob, qu8 *node);

int store_save(const tony_app *app, qu8 node);
/* Load and apply; on any failure nothing changes and the code says why. */
int store_restore(tony_app *app, qu8 *node);

#endif
