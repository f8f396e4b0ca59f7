/* HAL in memory, for the protocol library the tests drive and for the
 * emulator: the caller sets sensors and the clock, reads the motors, and
 * the persistent store is a buffer (a file is the emulator's business). */
#include "hal.h"
#include "hal_mem.h"
#include "ram_store.h"

static tony_sense current;
static qu32 clock_ms;
static qu8 motors[2] = {TONY_STOP, TONY_STOP};
static qu8 store[RAM_STORE_HEAD + HAL_MEM_STORE_MAX];
static const ram_store ram = {store, HAL_MEM_STORE_MAX};
static qu8 store_dirty;

void hal_mem_set_sense(const tony_sense *in) { current = *in; }
void hal_mem_set_time(qu32 ms) { clock_ms = ms; }
qu8 hal_mem_motor(qu8 which) { return motors[which ? 1 : 0]; }
qu8 *hal_mem_store(qu16 *len)
{
    *len = ram_store_len(&ram);
    return ram_store_bytes(&ram);
}

int hal_mem_store_take_dirty(void)
{
    int d = store_dirty;
    store_dirty = 0;
    return d;
}
void hal_mem_store_set_len(qu16 len) { ram_store_set_len(&ram, len > HAL_MEM_STORE_MAX ? HAL_MEM_STORE_MAX : len); }

void hal_init(void) { clock_ms = 0; }
void hal_sense(tony_sense *out) { *out = current; }

void hal_drive(qu8 mode_a, qu8 mode_c)
{
    motors[0] = mode_a;
    motors[1] = mode_c;
}

qu32 hal_now_ms(void) { return clock_ms; }

void hal_wait_until(qu32 t)
{
    if ((qs32)(t - clock_ms) > 0)
        clock_ms = t;
}

const qu8 *hal_store_get(qu16 *len)
{
    return hal_mem_store(len);
}

qu8 *hal_store_begin(void)
{
    return ram_store_begin(&ram);
}

int hal_store_end(qu16 len)
{
    int err = ram_store_end(&ram, len);
    if (!err)
        store_dirty = 1;
    return err;
}

int hal_store_write(const qu8 *data, qu16 len)
{
    int err = ram_store_write(&ram, data, len);
    if (!err)
        store_dirty = 1;
    return err;
}

int hal_store_read(qu8 *data, qu16 len)
{
    return ram_store_read(&ram, data, len);
}

void hal_show(qu32 step, qu8 state, qu8 action, qs8 reward, qu8 explored)
{
    (void)step;
    (void)state;
    (void)action;
    (void)reward;
    (void)explored;
}
