/* The hardware abstraction every port implements (port/host, port/rcx,
 * port/arm). The application loop sees the robot only through these. */
#ifndef HAL_H
#define HAL_H

#include "qtypes.h"
#include "tony.h"

void hal_init(void);
/* Read both light sensors (0..100) and both touch sensors. */
void hal_sense(tony_sense *out);
/* Motor A and motor C, each TONY_FWD, TONY_BWD or TONY_STOP. */
void hal_drive(qu8 mode_a, qu8 mode_c);
/* Milliseconds since start; a deterministic test clock on the host. */
qu32 hal_now_ms(void);
/* Block until hal_now_ms() >= t; the host's clock jumps there instead. */
void hal_wait_until(qu32 t);
/* Persistent memory: one blob of up to HAL_STORE_MAX bytes that survives
 * restarts (and on the RCX, switching off), read and written where it
 * lives (the RCX has no RAM for a second copy):
 * - hal_store_get: the stored bytes and their count (0: nothing stored);
 * - hal_store_begin: the blob's memory, to write in place; until
 *   hal_store_end the store holds nothing (a reset halfway leaves nothing
 *   stored, never a length over half-written bytes);
 * - hal_store_end(len): the first len bytes are the store now; 0 on
 *   success, -1 when len is over HAL_STORE_MAX. */
#ifndef HAL_STORE_MAX
#define HAL_STORE_MAX 689 /* app/store.h's blob, with the seeker's 72 x 9 table */
#endif
const qu8 *hal_store_get(qu16 *len);
qu8 *hal_store_begin(void);
int hal_store_end(qu16 len);
/* Show one control step (LCD on the brick, a trace line on the host). */
void hal_show(qu32 step, qu8 state, qu8 action, qs8 reward, qu8 explored);

#endif
