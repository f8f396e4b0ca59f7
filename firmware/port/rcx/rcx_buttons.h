/* The RCX's buttons while the learner runs. brickOS keeps On-Off and RUN
 * for itself (RUN starts the program and, pressed again, asks it to stop:
 * the program then saves its table); PRGM and VIEW are the program's:
 *   PRGM, short     pause / resume (a pause saves the table), on release
 *   PRGM, held 2 s  greedy mode on / off: act on the table without
 *                   exploring or learning, or learn again
 *   VIEW, short     next LCD view: state and action, or the step count
 *   VIEW, held 2 s  reset the table (and save the empty one)
 * A short press acts when the button comes up, a hold once at 2 s (and
 * its release then does nothing). Pure logic on debounced key bits,
 * compiled for the host and tested. */
#ifndef RCX_BUTTONS_H
#define RCX_BUTTONS_H

#include "qtypes.h"

#define RCX_KEY_VIEW 0x04 /* brickOS dkey bits (dkey.h) */
#define RCX_KEY_PRGM 0x08

#define RCX_EV_PAUSE 0x01 /* events, as bits: one poll may bring several */
#define RCX_EV_VIEW 0x02
#define RCX_EV_RESET 0x04
#define RCX_EV_GREEDY 0x08 /* toggle greedy mode */

#define RCX_RESET_HOLD_MS 2000 /* either button's hold */
#define RCX_VIEWS 2 /* 0: state*100 + action, 1: step count */

typedef struct {
    qu8 down;     /* keys down at the last poll */
    qu8 held;     /* keys whose press has already acted as a hold */
    qu16 at[2];   /* when VIEW, PRGM went down (16-bit ms: holds are short) */
} rcx_buttons;

void rcx_buttons_init(rcx_buttons *b, qu8 keys);
/* keys: the debounced key bits now; returns RCX_EV_ bits. */
qu8 rcx_buttons_poll(rcx_buttons *b, qu8 keys, qu16 now_ms);
/* The step count's last four digits, carried from the last shown step to
 * this one (hal_show sees every step, so two differ by far less than
 * 65536): the H8/300 has no 32-bit division. Start from 0 at step 0. */
qu16 rcx_step_digits(qu16 digits, qu32 last, qu32 step);
/* The number the LCD shows in a view (0..9999). */
qu16 rcx_lcd_number(qu8 view, qu16 digits, qu8 state, qu8 action);

#endif
