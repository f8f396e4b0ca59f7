#include "seek.h" /* and tony.h */

void tony_init(tony_task *t, qu8 tolerance)
{
    t->tolerance = tolerance;
    t->last_light = 0;
    t->have_last = 0;
    t->last_action = 0;
    t->run = 0;
    t->escape = 0;
}

static qu8 light_relation(const tony_task *t, const tony_sense *in)
{
    qs16 d = (qs16)in->light_left - (qs16)in->light_right;
    if (d > (qs16)t->tolerance)
        return TONY_LIGHT_LEFT;
    if (-d > (qs16)t->tolerance)
        return TONY_LIGHT_RIGHT;
    return TONY_LIGHT_EQUAL;
}

/* Both tasks' rewards in quarter units, summed before one saturation:
 * tony's (light change - 2 on a touch - 3 on a long repeat) * 4 is
 * computed as light change * 4 - 8 - 12, which is the same number. The
 * seeker scales its light change alike (checked here) and adds its own
 * terms unscaled. */
typedef char light_change_scaled_alike[(SEEK_REWARD_SCALE == TONY_REWARD_SCALE) ? 1 : -1];

qu8 tony_task_observe(tony_task *t, const tony_sense *in, qs8 *reward, qu8 task)
{
    /* The light the robot seeks is the mean of both sensors, floored. */
    qu8 light = (qu8)(((qu16)in->light_left + in->light_right) >> 1);
    qu8 part = light_relation(t, in);
    qs16 r = 0;
    qu8 bit = t->run >= TONY_REPEAT_LIMIT; /* the seed's "same action 5 times" */
    if (t->have_last) {
        r = (qs16)(((qs16)light - (qs16)t->last_light) * TONY_REWARD_SCALE);
        if (task == TONY_TASK_REFLEX && !t->last_action && part == TONY_LIGHT_EQUAL)
            r += REFLEX_R_FORWARD; /* drove straight on, both motors forward, and reads alike */
    }
    if (in->front || in->rear)
        r += task ? SEEK_R_COLLISION : TONY_R_COLLISION * TONY_REWARD_SCALE;
    if (task) {
        r += SEEK_R_STEP;
        if (task == TONY_TASK_REFLEX) {
            if (in->front)
                t->escape = REFLEX_ESCAPE;
            else if (t->escape)
                t->escape--;
            bit = t->escape != 0; /* the reflex task's last bit: escaping */
        }
#if !defined(TONY_APP_CELLS) || TONY_APP_CELLS >= SEEK_STATES * SEEK_ACTIONS
        /* TONY_TASK_SEEK; a build whose table is the Tony Tank's alone (the
         * RCX: firmware/Makefile's RCX_MEM) refuses the seeker, and has no
         * code for it */
        else {
            part = (qu8)(part * SEEK_LEVELS + (light >= SEEK_LEVEL_MID) + (light >= SEEK_LEVEL_BRIGHT));
        }
#endif
    } else if (t->run > TONY_REPEAT_LIMIT) {
        r += TONY_R_REPEAT * TONY_REWARD_SCALE;
    }
    t->last_light = light;
    t->have_last = 1;
    if (reward)
        *reward = (qs8)(r > 127 ? 127 : (r < -128 ? -128 : r));
    return (qu8)(part * 8 + (in->front ? 4 : 0) + (in->rear ? 2 : 0) + bit);
}

void tony_act(tony_task *t, qu8 action)
{
    if (t->run && action == t->last_action) {
        if (t->run < 255)
            t->run++;
    } else {
        t->run = 1;
    }
    t->last_action = action;
}

void tony_motors(qu8 action, qu8 *mode_a, qu8 *mode_c)
{
    /* Counted down rather than divided: the RCX has no cheap divide. */
    qu8 a = 0;
    if (action >= TONY_ACTIONS)
        action = TONY_STOP * 3 + TONY_STOP; /* never drive on a bad index */
    while (action >= 3) {
        action = (qu8)(action - 3);
        a++;
    }
    *mode_a = a;
    *mode_c = action;
}
