/* What the brick keeps in persistent memory: node id, parameters, task,
 * mode, the pairing (key and counter floors) and the table, under a CRC. A
 * blob that fails its check is never used. Version 2 added task and mode
 * and room for the seeker's table, version 3 the pairing. */
#ifndef STORE_H
#define STORE_H

#include "auth.h"
#include "tony_app.h"

#define STORE_MAGIC 0x51 /* 'Q' */
#define STORE_VERSION 3
#define STORE_HEAD 39 /* 14 of settings, 25 of pairing */
/* Always the whole table buffer: the current task's table, then zeros. */
#define STORE_SIZE (STORE_HEAD + TONY_APP_CELLS + 2)

/* Serialise into blob (STORE_SIZE bytes). */
void store_pack(const tony_app *app, qu8 node, const brick_auth *auth, qu8 *blob);
/* Check a blob: QC_OK, or the protocol's bad_crc / bad_version code. */
int store_check(const qu8 *blob);
/* Apply a checked blob: parameters, task, mode, table, node, and when
 * auth is not 0 the pairing (a boot's; a Control restore keeps the
 * pairing and counters it has: they only go forward). */
int store_apply(tony_app *app, const qu8 *blob, qu8 *node, brick_auth *auth);

int store_save(const tony_app *app, qu8 node, const brick_auth *auth);
/* Load and apply; on any failure nothing changes and the code says why. */
int store_restore(tony_app *app, qu8 *node, brick_auth *auth);
/* The pairing and counter floors into the stored blob, the rest of it as
 * it was (a whole save of app when nothing valid is stored). */
int store_keep_auth(const tony_app *app, qu8 node, const brick_auth *auth);

#endif
