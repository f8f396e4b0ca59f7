/* What the brick keeps in persistent memory: node id, parameters, task,
 * mode and the table, under a CRC. A blob that fails its check is never
 * used. Version 2 added task and mode and room for the seeker's table. */
#ifndef STORE_H
#define STORE_H

#include "tony_app.h"

#define STORE_MAGIC 0x51 /* 'Q' */
#define STORE_VERSION 2
#define STORE_HEAD 14
/* Always the whole table buffer: the current task's table, then zeros. */
#define STORE_SIZE (STORE_HEAD + TONY_APP_CELLS + 2)

/* Serialise into blob (STORE_SIZE bytes). */
void store_pack(const tony_app *app, qu8 node, qu8 *blob);
/* Check a blob: QC_OK, or the protocol's bad_crc / bad_version code. */
int store_check(const qu8 *blob);
/* Apply a checked blob: parameters, task, mode, table, node. */
int store_apply(tony_app *app, const qu8 *blob, qu8 *node);

int store_save(const tony_app *app, qu8 node);
/* Load and apply; on any failure nothing changes and the code says why. */
int store_restore(tony_app *app, qu8 *node);

#endif
