#include "rcx_buttons.h"

void rcx_buttons_init(rcx_buttons *b, qu8 keys)
{
    /* keys already down at start (RUN's own press) are not new presses:
     * as if they had been held, their release does nothing */
    b->down = keys;
    b->held = keys;
    b->at[0] = b->at[1] = 0;
}

/* Per button: its key, its short-press event, its hold event. */
static const qu8 key_of[2] = {RCX_KEY_VIEW, RCX_KEY_PRGM};
static const qu8 short_ev[2] = {RCX_EV_VIEW, RCX_EV_PAUSE};
static const qu8 hold_ev[2] = {RCX_EV_RESET, RCX_EV_GREEDY};

qu8 rcx_buttons_poll(rcx_buttons *b, qu8 keys, qu16 now_ms)
{
    qu8 ev = 0, i;
    for (i = 0; i < 2; i++) {
        qu8 k = key_of[i];
        if (keys & k & ~b->down) { /* went down */
            b->at[i] = now_ms;
            b->held &= (qu8)~k;
        }
        if (b->held & k)
            continue; /* this press already acted, or began before the program */
        if ((keys & k) && (qu16)(now_ms - b->at[i]) >= RCX_RESET_HOLD_MS) {
            b->held |= k;
            ev |= hold_ev[i];
        } else if (b->down & ~keys & k) { /* came up before the hold */
            ev |= short_ev[i];
        }
    }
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
