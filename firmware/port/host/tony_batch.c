/* Many Tony Tank apps stepped in lockstep with the simulator, in-process:
 * the fast path for training the real C code. Each app is the brick's own
 * tony_app; only the sensors and motors go through arrays, not the HAL. */
#include "tony_app.h"

unsigned tb_app_size(void)
{
    return (unsigned)sizeof(tony_app);
}

/* task: TONY_TASK_TONY (0) or TONY_TASK_SEEK (1); each app then starts
 * as tony_app_init and tony_app_set leave it, learning from an empty table. */
int tb_init(tony_app *apps, unsigned n, unsigned task, unsigned algo, unsigned rounding,
            unsigned alpha, unsigned gamma, unsigned epsilon, const unsigned *seeds,
            unsigned tolerance)
{
    unsigned i;
    if (task >= TONY_TASK_COUNT || algo > 255 || rounding > 255 || alpha > 255 || gamma > 255 ||
        epsilon > 255 || tolerance > 255)
        return QC_E_PARAM;
    for (i = 0; i < n; i++) {
        qc_params p;
        int err;
        p.algo = (qu8)algo;
        p.rounding = (qu8)rounding;
        p.alpha = (qu8)alpha;
        p.gamma = (qu8)gamma;
        p.epsilon = (qu8)epsilon;
        p.seed = seeds[i];
        err = tony_app_init(&apps[i], &p, (qu8)tolerance, TONY_APP_PERIOD_MS);
        if (!err)
            err = tony_app_set(&apps[i], &p, (qu8)task);
        if (err)
            return err;
    }
    return QC_OK;
}

void tb_step(tony_app *apps, unsigned n, const qu8 *left, const qu8 *right, const qu8 *front,
             const qu8 *rear, const qu8 *reset, qu8 *mode_a, qu8 *mode_c)
{
    unsigned i;
    for (i = 0; i < n; i++) {
        tony_sense in;
        in.light_left = left[i];
        in.light_right = right[i];
        in.front = front[i];
        in.rear = rear[i];
        if (reset[i])
            tony_app_new_episode(&apps[i]);
        tony_app_decide(&apps[i], &in, &mode_a[i], &mode_c[i]);
    }
}

/* Bytes in app i's table: its task's n_states x n_actions. */
unsigned tb_table_size(const tony_app *apps, unsigned i)
{
    return (unsigned)apps[i].core.n_states * apps[i].core.n_actions;
}

/* App i's table, tb_table_size bytes. */
void tb_table(const tony_app *apps, unsigned i, qs8 *out)
{
    unsigned k, n = tb_table_size(apps, i);
    for (k = 0; k < n; k++)
        out[k] = apps[i].table[k];
}

/* Load a table into app i (the current task's size) and set its mode: how
 * a kept table is evaluated through the brick's own greedy mode. */
void tb_load(tony_app *apps, unsigned i, const qs8 *table, unsigned greedy)
{
    unsigned k, n = tb_table_size(apps, i);
    for (k = 0; k < n; k++)
        apps[i].table[k] = table[k];
    tony_app_set_greedy(&apps[i], (qu8)(greedy != 0));
}
