#include "tony_trace_app.h"
#include "hal.h"
#include "qcore.h" /* QC_ROUND_*, QC_GAMMA_ONE */
#include "tony_app.h" /* the seed's rates and timing, shared by both programs */

void tony_trace_default_params(qt_params *p, qu32 seed)
{
    p->algo = QT_WATKINS;
    p->rounding = QC_ROUND_STOCHASTIC;
    p->alpha = TONY_APP_ALPHA;
    p->gamma = QC_GAMMA_ONE;
    p->epsilon = TONY_APP_EPSILON;
    p->lambda = TONY_TRACE_LAMBDA;
    p->trace_kind = QT_REPLACE;
    p->reward_shift = 0;
    p->seed = seed;
}

int tony_trace_init(tony_trace_app *app, const qt_params *p, qu8 tolerance, qu16 period_ms)
{
    int err = qt_init(&app->core, app->table, app->trace, app->active, TONY_TRACE_CAP,
                      TONY_STATES, TONY_ACTIONS, p);
    if (err)
        return err;
    qt_clear_table(&app->core);
    tony_init(&app->task, tolerance);
    app->steps = 0;
    app->period_ms = period_ms;
    app->next_ms = hal_now_ms();
    return QC_OK;
}

int tony_trace_decide(tony_trace_app *app, const tony_sense *in, qu8 *mode_a, qu8 *mode_c)
{
    qs8 reward;
    qu8 state, action = 0, explored = 0;
    int err;
    state = tony_observe(&app->task, in, &reward);
    err = qt_step(&app->core, state, reward, 0, &action, &explored);
    if (err)
        return err;
    tony_act(&app->task, action);
    tony_motors(action, mode_a, mode_c);
    app->last_state = state;
    app->last_action = action;
    app->last_explored = explored;
    app->last_reward = reward;
    app->steps++;
    app->next_ms += app->period_ms;
    return QC_OK;
}

void tony_trace_new_episode(tony_trace_app *app)
{
    tony_init(&app->task, app->task.tolerance);
    qt_episode_start(&app->core);
}

int tony_trace_step(tony_trace_app *app)
{
    tony_sense in;
    qu8 ma, mc;
    int err;
    hal_sense(&in);
    err = tony_trace_decide(app, &in, &ma, &mc);
    if (err)
        return err;
    hal_drive(ma, mc);
    hal_show(app->steps - 1, app->last_state, app->last_action, app->last_reward, app->last_explored);
    return QC_OK;
}
