/* The improved light seeker (host/brickrl/seek.py is its twin): the Tony
 * Tank robot with a brightness level in the state, a cost for every step
 * and no penalty for repeating an action.
 *   state  = (relation * 3 + level) * 8 + front * 4 + rear * 2 + repeat:
 *            72 states; relation and repeat as in tony.h, level 0 under
 *            SEEK_LEVEL_MID, 1 under SEEK_LEVEL_BRIGHT, else 2 (mean light)
 *   reward = light change * 4 (0 on the first reading), -2 every step,
 *            -2 more while a touch sensor is closed, saturated to int8
 *   action = tony's: 9 motor actions, the same repeat counter.
 * It keeps its memory in a tony_task: tony_init, tony_act and tony_motors
 * serve it unchanged; its observe is tony_task_observe(TONY_TASK_SEEK):
 * one function with a task switch is smaller on the H8/300 than a copy,
 * and firmware/core has 2 KB. */
#ifndef SEEK_H
#define SEEK_H

#include "tony.h"

#define SEEK_STATES 72
#define SEEK_ACTIONS 9
#define SEEK_LEVELS 3
#define SEEK_LEVEL_MID 25    /* mean light from here on: level 1 */
#define SEEK_LEVEL_BRIGHT 40 /* and from here on: level 2 */
#define SEEK_R_STEP (-2)      /* every step, after the light change's scaling */
#define SEEK_R_COLLISION (-2) /* a touch sensor closed, likewise */
#define SEEK_REWARD_SCALE 4   /* the light change only */

/* State of the robot now; *reward is what the previous action earned. */
#define seek_observe(t, in, reward) tony_task_observe((t), (in), (reward), TONY_TASK_SEEK)

#endif
