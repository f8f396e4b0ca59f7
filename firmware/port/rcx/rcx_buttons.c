#include "rcx_buttons.h"

void rcx_buttons_init(rcx_buttons *b, qu8 keys)
{
    /* keys already down at start (RUN's own press) are not new presses:
     * as if they had been held, their release does nothing */
    b->down = keys;
    b->held = keys;
    b->at[0] = b->at[1] = 0;
}

/* Per button: its key, its short-press event, its hold event. A hold's
 * event is its key's bit, and the two buttons follow one another, so the
 * loop needs no tables: */
typedef char holds_are_their_keys[(RCX_EV_RESET == RCX_KEY_VIEW && RCX_EV_GREEDY == RCX_KEY_PRGM) ? 1 : -1];

qu8 rcx_buttons_poll(rcx_buttons *b, qu8 keys, qu16 now_ms)
{
    qu8 went = (qu8)(keys & ~b->down), came = (qu8)(b->down & ~keys);
    qu8 ev = 0, k = RCX_KEY_VIEW, short_ev = RCX_EV_VIEW, held = b->held;
    qu16 *at = b->at; /* at[0]: VIEW, at[1]: PRGM */
    for (;;) {
        if (went & k) { /* went down */
            *at = now_ms;
            held &= (qu8)~k;
        }
        /* unless this press already acted, or began before the program */
        if (!(held & k)) {
            if ((keys & k) && (qu16)(now_ms - *at) >= RCX_RESET_HOLD_MS) {
                held |= k;
                ev |= k; /* the hold's event */
            } else if (came & k) { /* came up before the hold */
                ev |= short_ev;
            }
        }
        if (k == RCX_KEY_PRGM)
            break;
        k = RCX_KEY_PRGM;
        short_ev = RCX_EV_PAUSE;
        at++;
    }
    b->held = held;
    b->down = keys;
    return ev;
}

/* No divide: the H8/300 has none (the remainder routine is not linked). The
 * same sum and remainder as (digits + since % 10000) % 10000 in unsigned
 * int, for any digits. */
qu16 rcx_step_digits(qu16 digits, qu32 last, qu32 step)
{
    qu16 since = (qu16)(step - last);
    unsigned int r;
    while (since >= 10000u)
        since = (qu16)(since - 10000u);
    r = digits + since;
    while (r >= 10000u)
        r -= 10000u;
    return (qu16)r;
}

qu16 rcx_lcd_number(qu8 view, qu16 digits, qu8 state, qu8 action)
{
    return view == 1 ? digits : (qu16)(state * 100u + action);
}
