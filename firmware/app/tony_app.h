/* The application loop shared by every port: sense, learn, act, wait. */
#ifndef TONY_APP_H
#define TONY_APP_H

#include "qcore.h"
#include "seek.h" /* and tony.h */

/* The table has room for the larger task's, the seeker's 72 x 9, unless a
 * port's memory is too small for it: the RCX builds with the Tony Tank's
 * 24 x 9 alone (firmware/Makefile RCX_MEM), and refuses the seeker. */
#ifndef TONY_APP_CELLS
#define TONY_APP_CELLS (SEEK_STATES * SEEK_ACTIONS)
#endif
#define TONY_APP_HAS_SEEK (TONY_APP_CELLS >= SEEK_STATES * SEEK_ACTIONS)

typedef struct {
    qc_core core; /* its n_states x n_actions: the current task's shape */
    tony_task task;
    qs8 table[TONY_APP_CELLS]; /* cells past the current shape stay 0 */
    qu32 steps;
    qu32 next_ms;
    qu16 period_ms;
    qu8 task_id; /* TONY_TASK_TONY, TONY_TASK_SEEK or TONY_TASK_REFLEX */
    qu8 greedy;  /* 1: act on the table, neither exploring nor learning */
    /* the last step, for telemetry */
    qu8 last_state, last_action; /* these four in Telemetry's order (brick_link.c) */
    qs8 last_reward;
    qu8 last_explored;
    tony_sense last_sense;
    qu8 motor_a, motor_c;
} tony_app;

/* The seed's parameters: LEARN_RATE 0.45, RANDOM_EXPLORATION 0.15, gamma 1. */
#define TONY_APP_ALPHA 115   /* 115/256 = 0.449 */
#define TONY_APP_EPSILON 38  /* 38/256 = 0.148 */
#define TONY_APP_TOLERANCE 3 /* light units either way still count as equal */
#define TONY_APP_PERIOD_MS 100

/* The reflex task's schedule: at every 64th step (steps % 64 == 0) that
 * learns, epsilon falls by 1/256 down to 0 and alpha by 1/256 down to
 * 20/256, from what SetParams gave (from 38 and 115: epsilon 0 after 4
 * robot-minutes of learning, alpha 20/256 after 10). */
#define REFLEX_EVERY_MASK 63
#define REFLEX_ALPHA_END 20

void tony_app_default_params(qc_params *p, qu32 seed);
/* The seed's task (TONY_TASK_TONY), learning, with an empty table. */
int tony_app_init(tony_app *app, const qc_params *p, qu8 tolerance,
                  qu16 period_ms);
/* New parameters and task; refused whole (QC_E_PARAM) for an unknown task
 * or bad parameters, or a task whose table is larger than TONY_APP_CELLS
 * (the seeker's, on the RCX). The PRNG restarts from p->seed. Another task than the
 * current one empties the table (its shape changes) and restarts the
 * task's memory; the same task keeps both. */
int tony_app_set(tony_app *app, const qc_params *p, qu8 task);
/* 1: greedy mode (each step acts on qc_greedy, draws nothing, learns
 * nothing), 0: learning. A change forgets the last transition. */
void tony_app_set_greedy(tony_app *app, qu8 greedy);
/* One control step: sense, learn, act. The caller waits until next_ms. */
int tony_app_step(tony_app *app);
/* The step without the hardware: readings in, motor modes out. */
int tony_app_decide(tony_app *app, const tony_sense *in, qu8 *mode_a, qu8 *mode_c);
/* A new episode (the robot was carried elsewhere): no reward for the jump. */
void tony_app_new_episode(tony_app *app);

#endif
