/* Pure sensor scaling for the RCX, compiled for the host too and tested
 * there. Wiring (docs/brick.md): left light + front touch stacked on input 1,
 * right light + rear touch stacked on input 3. A closed touch sensor
 * shorts the input, pulling the 10-bit value near 0, which an active light
 * sensor never reads (its brightest white is about 322). */
#ifndef RCX_SENSE_H
#define RCX_SENSE_H

#include "qtypes.h"

#define RCX_TOUCH_BELOW 100 /* raw 10-bit value under which touch is closed */

/* brickOS's LIGHT(): 147 - raw / 7, clamped to 0..100. */
qu8 rcx_light_pct(qu16 raw10);
qu8 rcx_touch_closed(qu16 raw10);

#endif
