/* The application loop shared by every port: sense, learn, act, wait. */
#ifndef TONY_APP_H
#define TONY_APP_H

#include "qcore.h"
#include "tony.h"

typedef struct {
    qc_core core;
    tony_task task;
    qs8 table[TONY_STATES * TONY_ACTIONS];
    qu32 steps;
    qu32 next_ms;
    qu16 period_ms;
    /* the last step, for telemetry */
    qu8 last_state, last_action, last_explored;
    qs8 last_reward;
    tony_sense last_sense;
    qu8 motor_a, motor_c;
} tony_app;

/* The seed's parameters: LEARN_RATE 0.45, RANDOM_EXPLORATION 0.15, gamma 1. */
#define TONY_APP_ALPHA 115   /* 115/256 = 0.449 */
#define TONY_APP_EPSILON 38  /* 38/256 = 0.148 */
#define TONY_APP_TOLERANCE 3 /* light units either way still count as equal */
#define TONY_APP_PERIOD_MS 100

void tony_app_default_params(qc_params *p, qu32 seed);
int tony_app_init(tony_app *app, const qc_params *p, qu8 tolerance,
                  qu16 period_ms);
/* One control step: sense, learn, act. The caller waits until next_ms. */
int tony_app_step(tony_app *app);
/* The step without the hardware: readings in, motor modes out. */
int tony_app_decide(tony_app *app, const tony_sense *in, qu8 *mode_a, qu8 *mode_c);
/* A new episode (the robot was carried elsewhere): no reward for the jump. */
void tony_app_new_episode(tony_app *app);

#endif
