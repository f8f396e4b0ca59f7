/* The Tony Tank light seeker as a learning task: sensors -> state and
 * reward, action -> motor modes. 3 light relations x front x rear x
 * "same action 5 times" = 24 states; 3 x 3 motor modes = 9 actions.
 * The improved seeker (seek.h) shares its struct, its action side and,
 * through tony_task_observe, its sensor side. */
#ifndef TONY_H
#define TONY_H

#include "qtypes.h"

#define TONY_STATES 24
#define TONY_ACTIONS 9

/* The tasks a tony_task can observe for (SetParams.task in the DBC). */
#define TONY_TASK_TONY 0 /* the seed's task, this header */
#define TONY_TASK_SEEK 1 /* the improved seeker, seek.h */
#define TONY_TASK_REFLEX 2 /* learned seeking over a bump reflex, below */
#define TONY_TASK_COUNT 3

/* Light relation, the most significant part of the state index. */
#define TONY_LIGHT_LEFT 0  /* left brighter than right by more than tol */
#define TONY_LIGHT_RIGHT 1 /* right brighter than left by more than tol */
#define TONY_LIGHT_EQUAL 2

/* Motor modes; action = mode_a * 3 + mode_c. */
#define TONY_FWD 0
#define TONY_BWD 1
#define TONY_STOP 2

#define TONY_REPEAT_LIMIT 5 /* state bit at 5 in a row, penalty beyond */
#define TONY_R_COLLISION (-2)
#define TONY_R_REPEAT (-3)
/* Rewards reach the core in quarter units: a step's light change is one or
 * two units, which the int8 table (1 LSB = 1 unit) could barely resolve.
 * Every term is scaled alike, so the seed's proportions are kept. */
#define TONY_REWARD_SCALE 4

/* The reflex task (experiments/light_reflex.py found it): the seed's state
 * with the repeat bit standing for "escaping" (a front touch, and the
 * REFLEX_ESCAPE steps after it); only the rows with none of touch and
 * escape are learned: in the others tony_app drives the escape script
 * (back off, then turn on the spot; a rear touch drives on). Reward: the
 * seeker's (light change x 4, -2 a step, -2 on a touch) and +3 when the
 * robot drove straight on (both motors forward) and both sensors read
 * alike: far from the lamp the light barely changes, and only driving on
 * finds it; where one side is brighter, turning toward it must win on
 * its own. */
#define REFLEX_ESCAPE 9 /* steps of escape a front touch starts */
#define REFLEX_TURN 6   /* ... the last of them turning on the spot */
#define REFLEX_R_FORWARD 3

typedef struct {
    qu8 light_left;  /* 0..100 */
    qu8 light_right; /* 0..100 */
    qu8 front;       /* touch closed: 1 */
    qu8 rear;
} tony_sense;

typedef struct {
    qu8 tolerance;
    qu8 last_light;
    qu8 have_last;
    qu8 last_action;
    qu8 run; /* how many times in a row last_action was taken, capped */
    qu8 escape; /* the reflex task: escape steps left */
} tony_task;

void tony_init(tony_task *t, qu8 tolerance);
/* State of the robot now; *reward is what the previous action earned. */
#define tony_observe(t, in, reward) tony_task_observe((t), (in), (reward), TONY_TASK_TONY)
/* The same for either task (TONY_TASK_*): one function is smaller on the
 * H8/300 than a copy per task. Any task but TONY_TASK_TONY is the seeker. */
qu8 tony_task_observe(tony_task *t, const tony_sense *in, qs8 *reward, qu8 task);
/* Record the action about to be taken (for the repeat counter). */
void tony_act(tony_task *t, qu8 action);
void tony_motors(qu8 action, qu8 *mode_a, qu8 *mode_c);

#endif
