#ifndef HAL_MEM_H
#define HAL_MEM_H

#include "tony.h"

#define HAL_MEM_STORE_MAX 1024

void hal_mem_set_sense(const tony_sense *in);
void hal_mem_set_time(qu32 ms);
qu8 hal_mem_motor(qu8 which);
qu8 *hal_mem_store(qu16 *len);
void hal_mem_store_set_len(qu16 len);
/* 1 once after each write to the store (the emulator then saves its file). */
int hal_mem_store_take_dirty(void);

#endif
