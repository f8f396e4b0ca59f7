/* What the RCX's main loop and its HAL share. */
#ifndef RCX_PORT_H
#define RCX_PORT_H

#include "qtypes.h"

extern qu8 rcx_view; /* the LCD view (rcx_buttons.h) */
/* Show the last step in the current view, or PAUS while paused. */
void rcx_redraw(qu8 running);

#endif
