/* The Tony Tank learner with eligibility traces (Watkins's Q(lambda) or
 * SARSA(lambda), qtrace.h): the application loop of the RCX's second
 * program (port/rcx/main_qlambda.c). It sits beside tony_app and shares
 * none of its memory: the Tony Tank program (tony_app + qcore) does not
 * link it and keeps its size. */
#ifndef TONY_TRACE_APP_H
#define TONY_TRACE_APP_H

#include "qtrace.h"
#include "tony.h"

#define TONY_TRACE_CELLS (TONY_STATES * TONY_ACTIONS)
/* At gamma * lambda = 115/128 and floor decay, a trace of 1.0 is 0 after 23
 * steps: 32 cells hold every live trace; a full list drops its weakest. */
#define TONY_TRACE_CAP 32

typedef struct {
    qt_core core;
    tony_task task;
    qs8 table[TONY_TRACE_CELLS];
    qu8 trace[TONY_TRACE_CELLS];
    qu16 active[TONY_TRACE_CAP];
    qu32 steps;
    qu32 next_ms;
    qu16 period_ms;
    qu8 last_state, last_action, last_explored;
    qs8 last_reward;
} tony_trace_app;

/* The seed's alpha 0.45 and epsilon 0.15, gamma 1 as the seed's rule, lambda 0.9,
 * replacing traces, Watkins's cut, stochastic rounding, reward scale 1. */
#define TONY_TRACE_LAMBDA 115 /* 115/128 = 0.898 */
void tony_trace_default_params(qt_params *p, qu32 seed);
int tony_trace_init(tony_trace_app *app, const qt_params *p, qu8 tolerance, qu16 period_ms);
/* Readings in, motor modes out: observe, learn over the traces, act. */
int tony_trace_decide(tony_trace_app *app, const tony_sense *in, qu8 *mode_a, qu8 *mode_c);
/* One control step on the HAL. */
int tony_trace_step(tony_trace_app *app);
void tony_trace_new_episode(tony_trace_app *app);

#endif
