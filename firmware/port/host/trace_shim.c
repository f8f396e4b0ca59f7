/* The trace learners for the host's Python: struct sizes for the ctypes
 * binding (host/brickrl/tracelib.py), and whole random-walk runs in C so a
 * benchmark of thousands of runs does not cross ctypes at every step. */
#include "qcore.h"
#include "qrng.h"
#include "qtrace.h"
#include "qvalue.h"

unsigned qt_core_size(void)
{
    return (unsigned)sizeof(qt_core);
}

unsigned qt_params_size(void)
{
    return (unsigned)sizeof(qt_params);
}

unsigned qv_core_size(void)
{
    return (unsigned)sizeof(qv_core);
}

unsigned qv_params_size(void)
{
    return (unsigned)sizeof(qv_params);
}

#define WALK_MAX 64
#define WALK_EPISODE 16384

/* The n-state random walk (Sutton and Barto, Example 6.2 and 7.1): states
 * 0..n-1, the start in the middle, left or right with probability 1/2 on
 * the top bit of an xorshift32 draw from env_seed; stepping off the left
 * end pays r_left, off the right end r_right, and ends the episode (state
 * n stands for the terminal). Every value starts at v0; out receives the
 * n values after each of the episodes (episodes x n bytes). Returns the
 * core's error code (QT_E_FULL for an episode over WALK_EPISODE steps). */
int qv_random_walk(const qv_params *p, qu16 n, qs8 v0, qs16 r_left, qs16 r_right,
                   qu16 episodes, qu32 env_seed, qs8 *out)
{
    static qs8 v[WALK_MAX + 1];
    static qu8 tr[WALK_MAX + 1];
    static qu16 act[WALK_MAX + 1];
    static qu16 es[WALK_EPISODE];
    static qs16 er[WALK_EPISODE];
    qv_core c;
    qu32 env = qrng_seed(env_seed);
    qu16 e, i, s;
    int err;
    if (n == 0 || n > WALK_MAX)
        return QC_E_SHAPE;
    err = qv_init(&c, v, tr, act, (qu16)(n + 1), es, er, WALK_EPISODE, (qu16)(n + 1), p);
    if (err)
        return err;
    qv_fill(&c, v0);
    v[n] = 0;
    for (e = 0; e < episodes; e++) {
        s = (qu16)(n / 2);
        qv_episode_start(&c);
        err = qv_step(&c, s, 0, 0);
        while (!err) {
            if (qrng_next(&env) >> 31) {
                if (s + 1 == n) {
                    err = qv_step(&c, n, r_right, 1);
                    break;
                }
                s++;
            } else {
                if (s == 0) {
                    err = qv_step(&c, n, r_left, 1);
                    break;
                }
                s--;
            }
            err = qv_step(&c, s, 0, 0);
        }
        if (err)
            return err;
        for (i = 0; i < n; i++)
            out[(unsigned long)e * n + i] = v[i];
    }
    return QC_OK;
}
