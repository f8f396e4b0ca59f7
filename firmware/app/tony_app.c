#include <string.h>

#include "tony_app.h"
#include "hal.h"

/* Both tasks drive the same 9 motor actions. */
typedef char tasks_share_actions[(SEEK_ACTIONS == TONY_ACTIONS && SEEK_STATES >= TONY_STATES) ? 1 : -1];
typedef char tony_table_fits[(TONY_APP_CELLS >= TONY_STATES * TONY_ACTIONS) ? 1 : -1];

void tony_app_default_params(qc_params *p, qu32 seed)
{
    /* stochastic rounding: unbiased; see bench/results */
    static const qc_params seed_task = {QC_QLEARN, QC_ROUND_STOCHASTIC, TONY_APP_ALPHA, QC_GAMMA_ONE,
                                        TONY_APP_EPSILON, 0};
    *p = seed_task;
    p->seed = seed;
}

/* The core over the task's shape, the whole table emptied, the task's
 * memory restarted. */
static int start_task(tony_app *app, const qc_params *p, qu8 task)
{
#if TONY_APP_HAS_SEEK
    int err = qc_init(&app->core, app->table, task == TONY_TASK_SEEK ? SEEK_STATES : TONY_STATES,
                      TONY_ACTIONS, p);
#else
    int err = qc_init(&app->core, app->table, TONY_STATES, TONY_ACTIONS, p);
#endif
    if (err)
        return err;
    app->task_id = task;
    memset(app->table, 0, sizeof app->table);
    /* tony_init on the task; its qc_episode_start repeats what qc_init did
     * (have_prev = 0), and one call is shorter than tony_init's own */
    tony_app_new_episode(app);
    return QC_OK;
}

int tony_app_init(tony_app *app, const qc_params *p, qu8 tolerance,
                  qu16 period_ms)
{
    int err;
    app->task.tolerance = tolerance;
    err = start_task(app, p, TONY_TASK_TONY);
    if (err)
        return err;
    app->greedy = 0;
    app->steps = 0;
    app->motor_a = TONY_STOP;
    app->motor_c = TONY_STOP;
    app->period_ms = period_ms;
    app->next_ms = hal_now_ms();
    return QC_OK;
}

int tony_app_set(tony_app *app, const qc_params *p, qu8 task)
{
    /* Bad parameters are refused whole below too: qc_init (start_task's
     * first step) and qc_set_params check p before they change anything,
     * with qc_check_params's answer. Only an unknown task needs it here. */
    if (task >= TONY_TASK_COUNT || (task == TONY_TASK_SEEK && !TONY_APP_HAS_SEEK))
        return p ? QC_E_PARAM : QC_E_NULL; /* what qc_check_params put first */
    if (task != app->task_id)
        return start_task(app, p, task);
    return qc_set_params(&app->core, p);
}

void tony_app_set_greedy(tony_app *app, qu8 greedy)
{
    if (greedy != app->greedy)
        qc_episode_start(&app->core); /* learn nothing across the other mode's steps */
    app->greedy = greedy;
}

int tony_app_decide(tony_app *app, const tony_sense *in, qu8 *mode_a, qu8 *mode_c)
{
    qs8 reward;
    qu8 state;
    int err;
    state = tony_task_observe(&app->task, in, &reward, app->task_id);
    if (app->task_id == TONY_TASK_REFLEX) {
        if (!app->greedy && !((qu8)app->steps & REFLEX_EVERY_MASK)) {
            if (app->core.p.epsilon)
                app->core.p.epsilon--;
            if (app->core.p.alpha > REFLEX_ALPHA_END)
                app->core.p.alpha--;
        }
        if (state & 7) { /* touched or escaping: the script drives, the core waits */
            app->last_action = state & 4 ? TONY_BWD * 3 + TONY_BWD     /* front touch */
                               : state & 2 ? TONY_FWD * 3 + TONY_FWD   /* rear touch */
                               : app->task.escape > REFLEX_TURN ? TONY_BWD * 3 + TONY_BWD
                                                                : TONY_BWD * 3 + TONY_FWD;
            app->last_explored = 0;
            goto act;
        }
    }
    /* The action and whether it explored go straight to where the last
     * step is kept: qc_step writes neither unless it succeeds. */
    if (app->greedy) {
        app->last_action = qc_greedy(&app->core, state); /* no draw, no update */
        app->last_explored = 0;
    } else {
        err = qc_step(&app->core, state, reward, 0, &app->last_action, &app->last_explored);
        if (err)
            return err;
    }
act:
    tony_act(&app->task, app->last_action);
    tony_motors(app->last_action, &app->motor_a, &app->motor_c);
    *mode_a = app->motor_a;
    *mode_c = app->motor_c;
    app->last_state = state;
    app->last_reward = reward;
    app->last_sense = *in;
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
