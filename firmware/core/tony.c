#include "tony.h"

void tony_init(tony_task *t, qu8 tolerance)
{
    t->tolerance = tolerance;
    t->last_light = 0;
    t->have_last = 0;
    t->last_action = 0;
    t->run = 0;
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

qu8 tony_observe(tony_task *t, const tony_sense *in, qs8 *reward)
{
    /* The light the robot seeks is the mean of both sensors, floored. */
    qu8 light = (qu8)(((qu16)in->light_left + in->light_right) >> 1);
    qs16 r = 0;
    qu8 touch = (qu8)(in->front || in->rear);
    if (t->have_last)
        r = (qs16)light - (qs16)t->last_light;
    if (touch)
        r += TONY_R_COLLISION;
    if (t->run > TONY_REPEAT_LIMIT)
        r += TONY_R_REPEAT;
    t->last_light = light;
    t->have_last = 1;
    r = (qs16)(r * TONY_REWARD_SCALE);
    if (reward)
        *reward = (qs8)(r > 127 ? 127 : (r < -128 ? -128 : r));
    return (qu8)(light_relation(t, in) * 8 + (in->front ? 4 : 0) +
                 (in->rear ? 2 : 0) + (t->run >= TONY_REPEAT_LIMIT ? 1 : 0));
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
