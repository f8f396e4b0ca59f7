#include "tony_app.h"
#include "hal.h"

void tony_app_default_params(qc_params *p, qu32 seed)
{
    p->algo = QC_QLEARN;
    p->rounding = QC_ROUND_STOCHASTIC; /* unbiased; see bench/results */
    p->alpha = TONY_APP_ALPHA;
    p->gamma = QC_GAMMA_ONE;
    p->epsilon = TONY_APP_EPSILON;
    p->seed = seed;
}

int tony_app_init(tony_app *app, const qc_params *p, qu8 tolerance,
                  qu16 period_ms)
{
    int err = qc_init(&app->core, app->table, TONY_STATES, TONY_ACTIONS, p);
    if (err)
        return err;
    qc_clear_table(&app->core);
    tony_init(&app->task, tolerance);
    app->steps = 0;
    app->motor_a = TONY_STOP;
    app->motor_c = TONY_STOP;
    app->period_ms = period_ms;
    app->next_ms = hal_now_ms();
    return QC_OK;
}

int tony_app_decide(tony_app *app, const tony_sense *in, qu8 *mode_a, qu8 *mode_c)
{
    qs8 reward;
    qu8 state, action = 0, explored = 0;
    int err;
    state = tony_observe(&app->task, in, &reward);
    err = qc_step(&app->core, state, reward, 0, &action, &explored);
    if (err)
        return err;
    tony_act(&app->task, action);
    tony_motors(action, mode_a, mode_c);
    app->last_state = state;
    app->last_action = action;
    app->last_explored = explored;
    app->last_reward = reward;
    app->last_sense = *in;
    app->motor_a = *mode_a;
    app->motor_c = *mode_c;
    app->steps++;
    app->next_ms += app->period_ms;
    return QC_OK;
}

void tony_app_new_episode(tony_app *app)
{
    tony_init(&app->task, app->task.tolerance);
    qc_episode_start(&app->core);
}

int tony_app_step(tony_app *app)
{
    tony_sense in;
    qu8 ma, mc;
    int err;
    hal_sense(&in);
    err = tony_app_decide(app, &in, &ma, &mc);
    if (err)
        return err;
    hal_drive(ma, mc);
    hal_show(app->steps - 1, app->last_state, app->last_action, app->last_reward, app->last_explored);
    return QC_OK;
}
