#include "qtrace.h"
#include "qcore.h" /* QC_ROUND_*, QC_E_*, QC_GAMMA_ONE */
#include "qrng.h"

/* alpha * delta * trace carries 21 fraction bits: alpha 8, delta 7 (1/128
 * LSB), trace 6 (1/64). With |delta| <= 2^16 the magnitude is at most
 * 255 * 2^16 * 255 < 2^32 - 2^21, so it is rounded in unsigned 32 bits as
 * a magnitude and a sign: no signed shift, no overflow, no 64-bit type
 * (gcc 3.4 for the H8/300 would call a long long multiply from libgcc). */
#define NUDGE_BITS 21
#define NUDGE_ONE_LESS 0x1FFFFFUL /* 2^21 - 1 */
#define NUDGE_HALF 0x100000UL     /* 2^20 */
/* gamma * lambda: 7 + 7 fraction bits. */
#define GL_BITS 14
#define GL_MASK 0x3FFFUL

qs8 qt_nudge(qs8 v, qs32 delta, qu8 alpha, qu8 trace, qu8 rounding,
             qu32 draw)
{
    qu32 mag, off = 0;
    qs16 step, out;
    qu8 neg = (qu8)(delta < 0);
    mag = (qu32)(neg ? -delta : delta);
    mag = mag * alpha * trace;
    /* One draw per cell: its top 18 bits are the update's rounding offset
     * (times 8: 21 bits), its low 14 bits the trace decay's (apply). */
    if (rounding == QC_ROUND_STOCHASTIC)
        off = (draw >> 14) << 3;
    else if (rounding == QC_ROUND_HALF_UP)
        off = NUDGE_HALF;
    /* floor(x + off) for x = -mag is -ceil(mag - off) */
    if (neg)
        step = (qs16)-(qs16)((mag + (NUDGE_ONE_LESS - off)) >> NUDGE_BITS);
    else
        step = (qs16)((mag + off) >> NUDGE_BITS);
    out = (qs16)(v + step); /* |step| <= 2032: no overflow in 16 bits */
    if (out > 127)
        return 127;
    if (out < -128)
        return -128;
    return (qs8)out;
}

qs32 qt_reward_term(qs16 r, qs8 shift)
{
    /* a multiply, not a left shift: shifting a negative value is undefined */
    return (qs32)r * ((qs32)1 << (7 + shift));
}

qs32 qt_clamp_delta(qs32 d)
{
    if (d > QT_DELTA_MAX)
        return QT_DELTA_MAX;
    if (d < -QT_DELTA_MAX)
        return -QT_DELTA_MAX;
    return d;
}

int qt_check_common(qu8 rounding, qu8 gamma, qu8 lambda, qu8 kind,
                    qs8 shift)
{
    if (rounding >= QC_ROUND_COUNT || gamma > QC_GAMMA_ONE ||
        lambda > QT_LAMBDA_ONE || kind >= QT_KIND_COUNT ||
        shift < QT_SHIFT_MIN || shift > QT_SHIFT_MAX)
        return QC_E_PARAM;
    return QC_OK;
}

int qt_traces_init(qt_traces *t, qs8 *value, qu8 *trace, qu16 *active,
                   qu16 cap, qu16 n_cells)
{
    qu16 i;
    if (!t || !value || !trace || !active)
        return QC_E_NULL;
    if (n_cells == 0 || cap == 0)
        return QC_E_SHAPE;
    t->value = value;
    t->trace = trace;
    t->active = active;
    t->cap = cap;
    t->n_cells = n_cells;
    t->n_active = 0;
    for (i = 0; i < n_cells; i++)
        trace[i] = 0;
    return QC_OK;
}

void qt_traces_clear(qt_traces *t)
{
    qu16 i;
    for (i = 0; i < t->n_active; i++)
        t->trace[t->active[i]] = 0;
    t->n_active = 0;
}

void qt_traces_visit(qt_traces *t, qu16 c, qu8 kind)
{
    qu16 i, k;
    qu8 e = t->trace[c];
    if (e == 0) {
        if (t->n_active < t->cap) {
            t->active[t->n_active++] = c;
        } else {
            /* full: the weakest trace gives way (its cell learns least) */
            k = 0;
            for (i = 1; i < t->n_active; i++)
                if (t->trace[t->active[i]] < t->trace[t->active[k]])
                    k = i;
            t->trace[t->active[k]] = 0;
            t->active[k] = c;
        }
    }
    if (kind == QT_REPLACE)
        t->trace[c] = QT_TRACE_ONE;
    else
        t->trace[c] = (qu8)(e > 255 - QT_TRACE_ONE ? 255 : e + QT_TRACE_ONE);
}

void qt_traces_apply(qt_traces *t, qs32 delta, qu8 alpha, qu16 gl,
                     qu8 rounding, qu32 *rng)
{
    qu16 i = 0, c;
    qu32 draw = 0, e;
    qu8 stoch = (qu8)(rounding == QC_ROUND_STOCHASTIC);
    while (i < t->n_active) {
        c = t->active[i];
        if (stoch)
            draw = qrng_next(rng);
        t->value[c] = qt_nudge(t->value[c], delta, alpha, t->trace[c],
                               rounding, draw);
        /* Decay by floor (stochastic under stochastic rounding): a trace
         * reaches 0 and leaves the list, which keeps the list short. */
        e = ((qu32)t->trace[c] * gl + (stoch ? (draw & GL_MASK) : 0)) >> GL_BITS;
        t->trace[c] = (qu8)e;
        if (e == 0)
            t->active[i] = t->active[--t->n_active]; /* not yet visited: look at it next */
        else
            i++;
    }
}

/* ---- SARSA(lambda) and Watkins's Q(lambda) ---- */

int qt_check_params(const qt_params *p)
{
    if (!p)
        return QC_E_NULL;
    if (p->algo >= QT_ALGO_COUNT)
        return QC_E_PARAM;
    return qt_check_common(p->rounding, p->gamma, p->lambda, p->trace_kind,
                           p->reward_shift);
}

int qt_set_params(qt_core *c, const qt_params *p)
{
    int err;
    if (!c)
        return QC_E_NULL;
    err = qt_check_params(p);
    if (err)
        return err;
    c->p = *p;
    c->rng = qrng_seed(p->seed);
    qt_traces_clear(&c->t);
    return QC_OK;
}

int qt_init(qt_core *c, qs8 *q, qu8 *trace, qu16 *active, qu16 cap,
            qu16 n_states, qu8 n_actions, const qt_params *p)
{
    int err;
    if (!c || !q || !trace || !active)
        return QC_E_NULL;
    if (n_states == 0 || n_actions == 0 ||
        (qu32)n_states * n_actions > 0xFFFFUL || cap == 0)
        return QC_E_SHAPE;
    err = qt_check_params(p);
    if (err)
        return err;
    qt_traces_init(&c->t, q, trace, active, cap, (qu16)(n_states * n_actions));
    c->n_states = n_states;
    c->n_actions = n_actions;
    c->have_prev = 0;
    c->prev_s = 0;
    c->prev_a = 0;
    return qt_set_params(c, p);
}

void qt_clear_table(qt_core *c)
{
    qu16 i;
    for (i = 0; i < c->t.n_cells; i++)
        c->t.value[i] = 0;
}

void qt_episode_start(qt_core *c)
{
    c->have_prev = 0;
    qt_traces_clear(&c->t);
}

qu8 qt_greedy(const qt_core *c, qu16 s)
{
    const qs8 *row = c->t.value + (qu16)(s * c->n_actions);
    qu8 a, best = 0;
    for (a = 1; a < c->n_actions; a++)
        if (row[a] > row[best])
            best = a;
    return best;
}

static qu8 draw_below(qt_core *c, qu8 n)
{
    return (qu8)(((qrng_next(&c->rng) >> 16) * n) >> 16);
}

int qt_select(qt_core *c, qu16 s, qu8 *action, qu8 *explored)
{
    const qs8 *row;
    qu8 explore, a, first = 0, ties = 1, k;
    if (!c || !action)
        return QC_E_NULL;
    if (s >= c->n_states)
        return QC_E_STATE;
    explore = (qu8)((qu8)(qrng_next(&c->rng) >> 24) < c->p.epsilon);
    if (explored)
        *explored = explore;
    if (explore) {
        *action = draw_below(c, c->n_actions);
        return QC_OK;
    }
    row = c->t.value + (qu16)(s * c->n_actions);
    for (a = 1; a < c->n_actions; a++) {
        if (row[a] > row[first]) {
            first = a;
            ties = 1;
        } else if (row[a] == row[first]) {
            ties++;
        }
    }
    if (ties == 1) {
        *action = first;
        return QC_OK;
    }
    k = draw_below(c, ties);
    for (a = first;; a++)
        if (row[a] == row[first] && k-- == 0)
            break;
    *action = a;
    return QC_OK;
}

/* Learn from (prev_s, prev_a, r, s, a2): delta from the values before any
 * change, the previous cell's trace raised, every listed cell moved. */
static void learn(qt_core *c, qs16 r, qu16 s, qu8 a2, qu8 terminal)
{
    const qs8 *row = c->t.value + (qu16)(s * c->n_actions);
    qu16 cell = (qu16)(c->prev_s * c->n_actions + c->prev_a);
    qs32 delta = qt_reward_term(r, c->p.reward_shift) -
                 (qs32)c->t.value[cell] * QC_GAMMA_ONE;
    qu16 gl = 0; /* terminal, or Watkins after an exploratory a2: cut */
    qs8 best;
    if (!terminal) {
        if (c->p.algo == QT_SARSA_LAMBDA) {
            delta += (qs32)c->p.gamma * row[a2];
            gl = (qu16)((qu16)c->p.gamma * c->p.lambda);
        } else {
            best = row[qt_greedy(c, s)];
            delta += (qs32)c->p.gamma * best;
            /* a2 tying with the best is greedy: the trace goes on */
            if (row[a2] == best)
                gl = (qu16)((qu16)c->p.gamma * c->p.lambda);
        }
    }
    qt_traces_visit(&c->t, cell, c->p.trace_kind);
    qt_traces_apply(&c->t, qt_clamp_delta(delta), c->p.alpha, gl,
                    c->p.rounding, &c->rng);
}

int qt_step(qt_core *c, qu16 s, qs16 r, qu8 terminal, qu8 *action,
            qu8 *explored)
{
    qu8 a = 0;
    int err;
    if (!c || !action)
        return QC_E_NULL;
    if (s >= c->n_states)
        return QC_E_STATE;
    if (terminal) {
        if (c->have_prev)
            learn(c, r, s, 0, 1);
        qt_episode_start(c); /* the cut left no trace; forget the transition */
        return QC_OK;
    }
    err = qt_select(c, s, &a, explored);
    if (err)
        return err;
    if (c->have_prev)
        learn(c, r, s, a, 0);
    c->prev_s = s;
    c->prev_a = a;
    c->have_prev = 1;
    *action = a;
    return QC_OK;
}
