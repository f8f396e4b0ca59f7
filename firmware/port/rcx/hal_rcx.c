/* The RCX's HAL on brickOS. */
#include <conio.h>
#include <dlcd.h>
#include <dmotor.h>
#include <dsensor.h>
#include <persistent.h>
#include <time.h>
#include <unistd.h>

#include "hal.h"
#include "ram_store.h"
#include "rcx_buttons.h"
#include "rcx_port.h"
#include "rcx_sense.h"

/* Light pad values while the stacked touch sensor is pressed are not
 * light: keep the last real reading so the light delta stays honest. */
static qu8 last_left = 50, last_right = 50;

void hal_init(void)
{
    /* ds_active(&SENSOR_1), then ds_active(&SENSOR_3): brickOS's inline
     * function picks the bit by comparing the sensor's address with each
     * pad's, and gcc 3.4 keeps those comparisons for SENSOR_1 (AD_C, bit 2;
     * SENSOR_3 is AD_A, bit 0). The same two bit sets, straight: */
    bit_set(&ds_activation, 2);
    bit_set(&ds_activation, 0);
    motor_a_speed(MAX_SPEED);
    motor_c_speed(MAX_SPEED);
}

/* One input, its unscaled reading: its touch sensor's state, and its light
 * when that is open. (ds_scale here, once, rather than at each call.) */
static qu8 side(unsigned reading, qu8 *light)
{
    qu16 raw = (qu16)ds_scale(reading);
    qu8 touch = rcx_touch_closed(raw);
    if (!touch)
        *light = rcx_light_pct(raw);
    return touch;
}

void hal_sense(tony_sense *out)
{
    out->front = side(SENSOR_1, &last_left);
    out->rear = side(SENSOR_3, &last_right);
    out->light_left = last_left;
    out->light_right = last_right;
}

/* brickOS's fwd and rev follow TONY_FWD and TONY_BWD by one; anything
 * else brakes. */
typedef char directions_line_up[(fwd == TONY_FWD + 1 && rev == TONY_BWD + 1 && TONY_BWD == 1) ? 1 : -1];

static MotorDirection direction(qu8 mode)
{
    return mode <= TONY_BWD ? (MotorDirection)(mode + 1) : brake;
}

void hal_drive(qu8 mode_a, qu8 mode_c)
{
    motor_a_dir(direction(mode_a));
    motor_c_dir(direction(mode_c));
}

qu32 hal_now_ms(void)
{
    return (qu32)get_system_up_time();
}

/* hal_wait_until: in main_qlambda.c, the one RCX program that waits (tonyq's
 * loop steps when brick_poll finds the time has come). */

/* brickOS keeps a program's memory while the brick is off and between runs,
 * but each run starts with .data copied afresh from the download and .bss
 * cleared (program_run in brickOS's kernel/program.c): only the text
 * segment is left alone, and brickOS's __persistent puts data there. A new
 * download brings zeros: nothing stored. */
static qu8 persist[RAM_STORE_HEAD + HAL_STORE_MAX] __persistent = {0};
static const ram_store ram = {persist, HAL_STORE_MAX};

const qu8 *hal_store_get(qu16 *len)
{
    *len = ram_store_len(&ram);
    return ram_store_bytes(&ram);
}

qu8 *hal_store_begin(void)
{
    return ram_store_begin(&ram);
}

int hal_store_end(qu16 len)
{
    return ram_store_end(&ram, len);
}

qu8 rcx_view;
qu8 rcx_note;
static qu32 shown_step;
static qu16 shown_digits;
static qu8 shown_state, shown_action;

void rcx_redraw(qu8 running)
{
    qu8 greedy = rcx_greedy();
    if (rcx_note) {
        rcx_note--;
        cputs(greedy ? "GrEE" : "LErn");
    } else if (running) {
        lcd_unsigned(rcx_lcd_number(rcx_view, shown_digits, shown_state, shown_action));
    } else {
        cputs("PAUS");
    }
    /* greedy mode: the quartered circle, whole, beside whatever is shown */
    if (greedy) {
        dlcd_show(LCD_CIRCLE_0);
        dlcd_show(LCD_CIRCLE_1);
        dlcd_show(LCD_CIRCLE_2);
        dlcd_show(LCD_CIRCLE_3);
    } else {
        dlcd_hide(LCD_CIRCLE_0);
        dlcd_hide(LCD_CIRCLE_1);
        dlcd_hide(LCD_CIRCLE_2);
        dlcd_hide(LCD_CIRCLE_3);
    }
    lcd_refresh();
}

void hal_show(qu32 step, qu8 state, qu8 action, qs8 reward, qu8 explored)
{
    (void)reward;
    (void)explored;
    shown_digits = rcx_step_digits(shown_digits, shown_step, step);
    shown_step = step;
    shown_state = state;
    shown_action = action;
    rcx_redraw(1);
}
