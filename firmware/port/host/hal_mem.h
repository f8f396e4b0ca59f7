#ifndef HAL_MEM_H
#define HAL_MEM_H

#include "tony.h"

#define HAL_MEM_STORE_MAX 1024

void hal_mem_set_sense(const tony_sense *in);
void hal_mem_set_time(qu32 ms);
qu8 hal_mem_motor(qu8 which);
qu8 *hal_mem_store(qu16 *len);
void hal_mem_store_set_len(qu16 len);
/* Whole-blob copies in and out, for the tests (bs_store_load): 0 on
 * success; a read fails unless exactly len bytes are stored. */
int hal_store_write(const qu8 *data, qu16 len);
int hal_store_read(qu8 *data, qu16 len);
/* 1 once after each write to the store (the emulator then saves its file). */
int hal_mem_store_take_dirty(void);

#endif
