/* What the RCX's main loop and its HAL share. */
#ifndef RCX_PORT_H
#define RCX_PORT_H

#include "qtypes.h"

extern qu8 rcx_view; /* the LCD view (rcx_buttons.h) */
extern qu8 rcx_note; /* redraws left that name the mode just chosen */
#define RCX_NOTE_REDRAWS 12 /* about 1.2 s at one control step a 100 ms */
/* 1 while the learner is in greedy mode (main.c: whoever switched it, the
 * buttons or the host). */
qu8 rcx_greedy(void);
/* Show the last step in the current view, or PAUS while paused; after a
 * mode change GrEE or LErn for a while; a full circle in greedy mode. */
void rcx_redraw(qu8 running);

#endif
