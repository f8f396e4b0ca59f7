/* Fixed-point tabular learner: the part of the firmware that learns.
 *
 * Number formats (SPEC.md has the full definition):
 *   Q value  int8, 1 LSB = 1 reward unit, saturating at -128 and 127
 *   reward   int8, same unit
 *   alpha    uint8, alpha = byte / 256          (0 .. 0.996)
 *   gamma    uint8, gamma = byte / 128, <= 128  (0 .. 1.0)
 *   epsilon  uint8, epsilon = byte / 256        (0 .. 0.996)
 * The table belongs to the caller (no malloc); the core never divides. */
#ifndef QCORE_H
#define QCORE_H

#include "qtypes.h"

/* Update rules. */
#define QC_QLEARN 0 /* off-policy: bootstrap on max_a Q(s', a)   */
#define QC_SARSA 1  /* on-policy: bootstrap on Q(s', a')          */
#define QC_SEED 2   /* Tony Tank's Java rule: Q-learning, gamma 1 */
#define QC_ALGO_COUNT 3

/* How alpha * delta is brought back to whole LSBs. */
#define QC_ROUND_FLOOR 0      /* arithmetic shift: never swallows a -1     */
#define QC_ROUND_STOCHASTIC 1 /* unbiased: adds 15 random bits first       */
#define QC_ROUND_HALF_UP 2    /* nearest, ties up: kept to show it stalls  */
#define QC_ROUND_COUNT 3

#define QC_GAMMA_ONE 128

/* Error codes; every refused call leaves table, PRNG and memory untouched. */
#define QC_OK 0
#define QC_E_NULL 1
#define QC_E_SHAPE 2
#define QC_E_STATE 3
#define QC_E_ACTION 4
#define QC_E_PARAM 5

typedef struct {
    qu8 algo;
    qu8 rounding;
    qu8 alpha;
    qu8 gamma;
    qu8 epsilon;
    qu32 seed;
} qc_params;

typedef struct {
    qs8 *q; /* n_states rows of n_actions bytes, row-major */
    qu8 n_states;
    qu8 n_actions;
    qc_params p;
    qu32 rng;
    qu8 prev_s;
    qu8 prev_a;
    qu8 have_prev;
} qc_core;

int qc_check_params(const qc_params *p);
int qc_init(qc_core *c, qs8 *table, qu8 n_states, qu8 n_actions,
            const qc_params *p);
/* New parameters; the PRNG restarts from p->seed, the table is kept. */
int qc_set_params(qc_core *c, const qc_params *p);
void qc_clear_table(qc_core *c);
/* Forget the previous transition (start of an episode). */
void qc_episode_start(qc_core *c);

/* Lowest-index best action of s (no PRNG draw; s must be valid). */
qu8 qc_greedy(const qc_core *c, qu8 s);
/* Epsilon-greedy; ties among the best actions are broken at random. */
int qc_select(qc_core *c, qu8 s, qu8 *action, qu8 *explored);
/* One update of Q(s, a) for reward r and next state s2; a2 is the next
 * action (used by SARSA only). A terminal s2 has value 0. */
int qc_update(qc_core *c, qu8 s, qu8 a, qs8 r, qu8 s2, qu8 a2, qu8 terminal);
/* The agent loop in one call: r is the reward for the previous action,
 * s the state it led to. Learns from the previous transition and, unless
 * s is terminal, chooses the next action. */
int qc_step(qc_core *c, qu8 s, qs8 r, qu8 terminal, qu8 *action,
            qu8 *explored);

#endif
