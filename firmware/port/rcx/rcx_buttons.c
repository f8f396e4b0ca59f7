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

/* a * b mod 10000 in 16 bits: the packaged kernel has no 32-bit division
 * helper, and a product of two 16-bit numbers needs 32 */
static qu16 mulmod(qu16 a, qu16 b)
{
    qu16 r = 0;
    for (; b; b >>= 1) {
        if (b & 1u) {
            r = (qu16)(r + a);
            if (r >= 10000u)
                r = (qu16)(r - 10000u);
        }
        a = (qu16)(a + a);
        if (a >= 10000u)
            a = (qu16)(a - 10000u);
    }
    return r;
}

qu16 rcx_lcd_number(qu8 view, qu32 step, qu8 state, qu8 action)
{
    if (view == 1) /* the last four digits: hi * 65536 + lo, 65536 = 5536 mod 10000 */
        return (qu16)((mulmod((qu16)((qu16)(step >> 16) % 10000u), 5536u) + (qu16)step % 10000u) % 10000u);
    return (qu16)(state * 100u + action);
}
