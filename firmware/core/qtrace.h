/* Eligibility traces and the control learners built on them: SARSA(lambda)
 * and Watkins's Q(lambda). A unit of its own, beside qcore: the Tony Tank
 * program does not link it (its learner core stays within 2 KB on the RCX).
 *
 * Number formats (SPEC.md, "Traces", has the full definition):
 *   Q value    int8, 1 LSB = 1 reward unit after the reward scale, saturating
 *   reward     int16, scaled by 2^reward_shift (shift -7 .. 7) into the core
 *   trace      uint8, trace = byte / 64 (QT_TRACE_ONE), 0 .. 3.98
 *   alpha      uint8, byte / 256; epsilon uint8, byte / 256
 *   gamma      uint8, byte / 128, <= 128; lambda uint8, byte / 128, <= 128
 *   state      uint16 (342 states for the ball in a cup), action uint8
 * Bounded cost: a caller-owned list holds the cells whose trace is not 0
 * (at most `cap`); a step touches those cells only, never the whole table.
 * No malloc, no division. */
#ifndef QTRACE_H
#define QTRACE_H

#include "qtypes.h"

/* Control rules. */
#define QT_SARSA_LAMBDA 0 /* on-policy: target Q(s', a'), traces decay always */
#define QT_WATKINS 1      /* off-policy: target max Q(s'), traces cut after an exploratory a' */
#define QT_ALGO_COUNT 2

/* What a visit does to the trace of its cell. */
#define QT_ACCUMULATE 0 /* e += 1, saturating at 255/64 */
#define QT_REPLACE 1    /* e = 1 */
#define QT_KIND_COUNT 2

#define QT_TRACE_ONE 64   /* trace byte for 1.0 */
#define QT_LAMBDA_ONE 128 /* lambda byte for 1.0 */
#define QT_SHIFT_MIN (-7)
#define QT_SHIFT_MAX 7
/* |delta| is clamped here, in 1/128 LSB (512 LSB): keeps alpha * delta *
 * trace within 32 unsigned bits. A larger error saturates any cell with
 * alpha * trace >= 1/2 anyway. */
#define QT_DELTA_MAX 65536L

/* Error codes: qcore's (QC_OK .. QC_E_PARAM) and one more. */
#define QT_E_FULL 6 /* Monte Carlo: the episode buffer is full */

/* The trace engine: values, their traces (same shape) and the list of
 * cells whose trace is not 0. Shared by the control learners below and the
 * state-value learners (qvalue.h). Invariant: trace[c] != 0 exactly when c
 * is in active[0 .. n_active-1]. */
typedef struct {
    qs8 *value;   /* n_cells values */
    qu8 *trace;   /* n_cells traces */
    qu16 *active; /* cap cell indices */
    qu16 n_cells;
    qu16 cap;
    qu16 n_active;
} qt_traces;

typedef struct {
    qu8 algo;       /* QT_SARSA_LAMBDA or QT_WATKINS */
    qu8 rounding;   /* QC_ROUND_*: floor, stochastic, half-up */
    qu8 alpha;      /* / 256 */
    qu8 gamma;      /* / 128 */
    qu8 epsilon;    /* / 256 */
    qu8 lambda;     /* / 128 */
    qu8 trace_kind; /* QT_ACCUMULATE or QT_REPLACE */
    qs8 reward_shift;
    qu32 seed;
} qt_params;

typedef struct {
    qt_traces t; /* t.value: n_states rows of n_actions Q values */
    qu16 n_states;
    qu8 n_actions;
    qt_params p;
    qu32 rng;
    qu16 prev_s;
    qu8 prev_a;
    qu8 have_prev;
} qt_core;

/* ---- the engine (also used by qvalue.c) ---- */
/* Checks the shape and zeroes every trace (O(n_cells), once). */
int qt_traces_init(qt_traces *t, qs8 *value, qu8 *trace, qu16 *active,
                   qu16 cap, qu16 n_cells);
/* Every trace to 0, the list emptied: O(n_active). */
void qt_traces_clear(qt_traces *t);
/* A visit of cell c. A cell not yet in a full list takes the place of the
 * one with the smallest trace (the first such), whose trace becomes 0. */
void qt_traces_visit(qt_traces *t, qu16 c, qu8 kind);
/* value += alpha * delta * trace for every listed cell, then each trace
 * times gl (gamma * lambda, 14 fraction bits; 0 cuts them all); cells
 * whose trace reaches 0 leave the list. delta in 1/128 LSB. */
void qt_traces_apply(qt_traces *t, qs32 delta, qu8 alpha, qu16 gl,
                     qu8 rounding, qu32 *rng);
/* One cell's update: v + round(alpha * delta * trace / 64) saturated;
 * `draw` supplies the stochastic offset (ignored by the other roundings). */
qs8 qt_nudge(qs8 v, qs32 delta, qu8 alpha, qu8 trace, qu8 rounding,
             qu32 draw);
/* The reward in 1/128 LSB: r * 2^(7 + shift). */
qs32 qt_reward_term(qs16 r, qs8 shift);
qs32 qt_clamp_delta(qs32 d);
int qt_check_common(qu8 rounding, qu8 gamma, qu8 lambda, qu8 kind,
                    qs8 shift);

/* ---- SARSA(lambda) and Watkins's Q(lambda) ---- */
int qt_check_params(const qt_params *p);
/* The caller owns q (n_states * n_actions), trace (as many) and active
 * (cap entries). Traces are zeroed, the Q table is not (qt_clear_table). */
int qt_init(qt_core *c, qs8 *q, qu8 *trace, qu16 *active, qu16 cap,
            qu16 n_states, qu8 n_actions, const qt_params *p);
/* New parameters; the PRNG restarts from p->seed, traces are cleared. */
int qt_set_params(qt_core *c, const qt_params *p);
void qt_clear_table(qt_core *c);
/* Forget the previous transition and every trace. */
void qt_episode_start(qt_core *c);
/* Lowest-index best action (no draw; s must be valid). */
qu8 qt_greedy(const qt_core *c, qu16 s);
/* Epsilon-greedy with random tie-break, exactly as qc_select. */
int qt_select(qt_core *c, qu16 s, qu8 *action, qu8 *explored);
/* The agent loop: r is the reward for the previous action (int16, before
 * the reward scale), s the state it led to. Chooses a' first (both rules
 * need it), then learns from the previous transition over every listed
 * trace. A terminal s learns with value 0, clears the traces and chooses
 * nothing. */
int qt_step(qt_core *c, qu16 s, qs16 r, qu8 terminal, qu8 *action,
            qu8 *explored);

#endif
