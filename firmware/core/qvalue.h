/* State-value prediction on a byte table: TD(0), every-visit Monte Carlo
 * with a constant alpha, and TD(lambda) over the trace engine of qtrace.h.
 * A unit of its own (the Tony Tank program links none of it).
 *
 * Number formats as qtrace.h: values int8 (1 LSB = 1 reward unit after the
 * reward scale 2^reward_shift), rewards int16, alpha / 256, gamma and
 * lambda / 128, traces / 64, states uint16. No malloc, no division. */
#ifndef QVALUE_H
#define QVALUE_H

#include "qtrace.h"

#define QV_TD0 0     /* V(s) += alpha (r + gamma V(s') - V(s)) each step */
#define QV_MC 1      /* at the episode's end, backwards: G = r + gamma G, V(s) += alpha (G - V(s)) */
#define QV_TDLAMBDA 2 /* TD(0)'s error spread over the traces */
#define QV_ALGO_COUNT 3

typedef struct {
    qu8 algo;
    qu8 rounding; /* QC_ROUND_* */
    qu8 alpha;    /* / 256 */
    qu8 gamma;    /* / 128 */
    qu8 lambda;   /* / 128 (TD(lambda) only) */
    qu8 trace_kind;
    qs8 reward_shift;
    qu32 seed;
} qv_params;

typedef struct {
    qt_traces t; /* t.value: the n_states values; traces for TD(lambda) */
    qu16 n_states;
    qv_params p;
    qu32 rng;
    qu16 *ep_s; /* Monte Carlo: the episode so far, state and reward */
    qs16 *ep_r;
    qu16 ep_cap;
    qu16 ep_len;
    qu16 prev_s;
    qu8 have_prev;
} qv_core;

int qv_check_params(const qv_params *p);
/* trace/active/cap are needed by TD(lambda) only, ep_s/ep_r/ep_cap by Monte
 * Carlo only (NULL and 0 otherwise); a rule whose memory is missing is
 * refused (QC_E_PARAM). The value table is not cleared (qv_fill). */
int qv_init(qv_core *c, qs8 *v, qu8 *trace, qu16 *active, qu16 cap,
            qu16 *ep_s, qs16 *ep_r, qu16 ep_cap, qu16 n_states,
            const qv_params *p);
/* New parameters; the PRNG restarts, the episode and traces are dropped. */
int qv_set_params(qv_core *c, const qv_params *p);
void qv_fill(qv_core *c, qs8 value);
void qv_episode_start(qv_core *c);
/* r is the reward of the transition that led to s (int16, before the
 * reward scale); nothing is learned on the first step of an episode. A
 * terminal s has value 0 and ends the episode (Monte Carlo learns then).
 * QT_E_FULL: the Monte Carlo buffer is full; nothing changed. */
int qv_step(qv_core *c, qu16 s, qs16 r, qu8 terminal);

#endif
