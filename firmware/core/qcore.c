#include "qcore.h"
#include "qrng.h"

/* alpha * delta carries 15 fraction bits (alpha: 8, gamma and the reward
 * scale: 7). |alpha * delta| < 2^24, so adding 2^29 makes it positive and
 * the shift below is a floor without relying on signed right shifts. */
#define FRAC_BITS 15
#define BIAS 0x20000000L
#define BIAS_LSB 0x4000L

int qc_check_params(const qc_params *p)
{
    if (!p)
        return QC_E_NULL;
    if (p->algo >= QC_ALGO_COUNT || p->rounding >= QC_ROUND_COUNT ||
        p->gamma > QC_GAMMA_ONE)
        return QC_E_PARAM;
    return QC_OK;
}

int qc_set_params(qc_core *c, const qc_params *p)
{
    int err;
    if (!c)
        return QC_E_NULL;
    err = qc_check_params(p);
    if (err)
        return err;
    c->p = *p;
    c->rng = qrng_seed(p->seed);
    return QC_OK;
}

int qc_init(qc_core *c, qs8 *table, qu8 n_states, qu8 n_actions,
            const qc_params *p)
{
    int err;
    if (!c || !table)
        return QC_E_NULL;
    if (n_states == 0 || n_actions == 0)
        return QC_E_SHAPE;
    err = qc_set_params(c, p); /* checks p before it changes anything */
    if (err)
        return err;
    c->q = table;
    c->n_states = n_states;
    c->n_actions = n_actions;
    c->have_prev = 0;
    c->prev_s = 0;
    c->prev_a = 0;
    return QC_OK;
}

void qc_clear_table(qc_core *c)
{
    qu16 i, n = (qu16)c->n_states * c->n_actions;
    for (i = 0; i < n; i++)
        c->q[i] = 0;
}

void qc_episode_start(qc_core *c)
{
    c->have_prev = 0;
}

/* The first best action: the value of a state for the update targets, and a
 * deterministic policy to show. Acting uses pick_greedy below. */
qu8 qc_greedy(const qc_core *c, qu8 s)
{
    const qs8 *row = c->q + (qu16)s * c->n_actions;
    qu8 a, best = 0;
    for (a = 1; a < c->n_actions; a++)
        if (row[a] > row[best])
            best = a;
    return best;
}

/* Scaled by a multiply-high: a uniform index below n without a division. */
static qu8 draw_below(qc_core *c, qu8 n)
{
    return (qu8)(((qrng_next(&c->rng) >> 16) * n) >> 16);
}

/* The greedy choice breaks ties uniformly with one PRNG draw (only when
 * there is a tie): in an int8 table ties are common, and a fixed order
 * would favour whichever action happens to have the lowest index. */
static qu8 pick_greedy(qc_core *c, qu8 s)
{
    const qs8 *row = c->q + (qu16)s * c->n_actions;
    qu8 a, first = 0, ties = 1, k;
    for (a = 1; a < c->n_actions; a++) {
        if (row[a] > row[first]) {
            first = a;
            ties = 1;
        } else if (row[a] == row[first]) {
            ties++;
        }
    }
    if (ties == 1)
        return first;
    k = draw_below(c, ties);
    for (a = first;; a++)
        if (row[a] == row[first] && k-- == 0)
            return a;
}

int qc_select(qc_core *c, qu8 s, qu8 *action, qu8 *explored)
{
    qu8 explore;
    if (!c || !action)
        return QC_E_NULL;
    if (s >= c->n_states)
        return QC_E_STATE;
    /* One draw always decides; exploring takes a second for the action. */
    explore = (qu8)((qu8)(qrng_next(&c->rng) >> 24) < c->p.epsilon);
    *action = explore ? draw_below(c, c->n_actions) : pick_greedy(c, s);
    if (explored)
        *explored = explore;
    return QC_OK;
}

static qs8 saturate(qs32 v)
{
    if (v > 127)
        return 127;
    if (v < -128)
        return -128;
    return (qs8)v;
}

/* The value of the next state the target leans on. A separate function
 * also keeps h8300-hms-gcc 3.4.6 clear of an internal compiler error
 * (byte_reg) it hits when this branch is inlined into qc_update. */
static qs8 bootstrap(const qc_core *c, qu8 s2, qu8 a2, qu8 terminal)
    __attribute__((noinline));
static qs8 bootstrap(const qc_core *c, qu8 s2, qu8 a2, qu8 terminal)
{
    const qs8 *next = c->q + (qu16)s2 * c->n_actions;
    if (terminal)
        return 0;
    return next[c->p.algo == QC_SARSA ? a2 : qc_greedy(c, s2)];
}

/* x >> FRAC_BITS (15), as a word move and a 16-bit shift: h8300-hms-gcc
 * 3.4.6 compiles a 32-bit >> 15 taking bit 31 where bit 15 belongs
 * (0x80000000 >> 15 gave 0x10001 on the RCX; port/rcx/README.md), which
 * made every odd update even there. */
typedef char frac_is_15[(FRAC_BITS == 15) ? 1 : -1];
static qu32 shr_frac(qu32 x)
{
    return ((x >> 16) << 1) | (qu32)((qu16)x >> 15);
}

int qc_update(qc_core *c, qu8 s, qu8 a, qs8 r, qu8 s2, qu8 a2, qu8 terminal)
{
    qs8 *cell;
    qs32 boot, delta, scaled;
    qu32 offset = (qu32)BIAS;
    qu8 gamma;
    if (!c)
        return QC_E_NULL;
    if (s >= c->n_states || s2 >= c->n_states)
        return QC_E_STATE;
    if (a >= c->n_actions || a2 >= c->n_actions)
        return QC_E_ACTION;
    cell = c->q + (qu16)s * c->n_actions + a;
    gamma = c->p.algo == QC_SEED ? QC_GAMMA_ONE : c->p.gamma;
    boot = bootstrap(c, s2, a2, terminal);
    /* delta in 1/128 LSB: r + gamma * boot - Q(s, a) */
    delta = (qs32)r * QC_GAMMA_ONE + (qs32)gamma * boot -
            (qs32)*cell * QC_GAMMA_ONE;
    scaled = (qs32)c->p.alpha * delta;
    if (c->p.rounding == QC_ROUND_HALF_UP)
        offset += 1UL << (FRAC_BITS - 1);
    else if (c->p.rounding == QC_ROUND_STOCHASTIC)
        offset += qrng_next(&c->rng) >> (32 - FRAC_BITS);
    *cell = saturate((qs32)*cell + ((qs32)shr_frac((qu32)scaled + offset) - BIAS_LSB));
    return QC_OK;
}

int qc_step(qc_core *c, qu8 s, qs8 r, qu8 terminal, qu8 *action,
            qu8 *explored)
{
    qu8 a = 0;
    if (!c || !action)
        return QC_E_NULL;
    if (s >= c->n_states)
        return QC_E_STATE;
    if (terminal) {
        if (c->have_prev)
            qc_update(c, c->prev_s, c->prev_a, r, s, 0, 1);
        c->have_prev = 0;
        return QC_OK;
    }
    /* Textbook order: Q-learning learns before it chooses, SARSA must
     * choose a' first because its target depends on it. */
    /* qc_select cannot fail here: c, action and s are checked above */
    if (c->p.algo == QC_SARSA)
        qc_select(c, s, &a, explored);
    if (c->have_prev) /* Q-learning's a is 0 here, and unused */
        qc_update(c, c->prev_s, c->prev_a, r, s, a, 0);
    if (c->p.algo != QC_SARSA)
        qc_select(c, s, &a, explored);
    c->prev_s = s;
    c->prev_a = a;
    c->have_prev = 1;
    *action = a;
    return QC_OK;
}
