#include "rcx_buttons.h"

void rcx_buttons_init(rcx_buttons *b, qu8 keys)
{
    /* keys already down at start (RUN's own press) are not new presses */
    b->down = keys;
    b->held = 1;
    b->view_at = 0;
}

qu8 rcx_buttons_poll(rcx_buttons *b, qu8 keys, qu16 now_ms)
{
    qu8 pressed = (qu8)(keys & ~b->down), ev = 0;
    if (pressed & RCX_KEY_PRGM)
        ev |= RCX_EV_PAUSE;
    if (pressed & RCX_KEY_VIEW) {
        b->view_at = now_ms;
        b->held = 0;
    }
    if ((keys & RCX_KEY_VIEW) && !b->held && (qu16)(now_ms - b->view_at) >= RCX_RESET_HOLD_MS) {
        b->held = 1;
        ev |= RCX_EV_RESET;
    }
    if ((b->down & ~keys & RCX_KEY_VIEW) && !b->held)
        ev |= RCX_EV_VIEW;
    b->down = keys;
    return ev;
}

qu16 rcx_step_digits(qu16 digits, qu32 last, qu32 step)
{
    qu16 since = (qu16)(step - last);
    return (qu16)((digits + since % 10000u) % 10000u);
}

qu16 rcx_lcd_number(qu8 view, qu16 digits, qu8 state, qu8 action)
{
    return view == 1 ? digits : (qu16)(state * 100u + action);
}
