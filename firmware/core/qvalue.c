#include "qvalue.h"
#include "qcore.h" /* QC_ROUND_*, QC_E_*, QC_GAMMA_ONE */
#include "qrng.h"

#define G_BIAS 0x20000000UL /* 2^29: |gamma * G| < 2^24, so the shift floors */
#define G_BIAS_SHIFTED 0x400000L /* 2^29 >> 7 */

int qv_check_params(const qv_params *p)
{
    if (!p)
        return QC_E_NULL;
    if (p->algo >= QV_ALGO_COUNT)
        return QC_E_PARAM;
    return qt_check_common(p->rounding, p->gamma, p->lambda, p->trace_kind,
                           p->reward_shift);
}

int qv_set_params(qv_core *c, const qv_params *p)
{
    int err;
    if (!c)
        return QC_E_NULL;
    err = qv_check_params(p);
    if (err)
        return err;
    if ((p->algo == QV_TDLAMBDA && c->t.cap == 0) ||
        (p->algo == QV_MC && c->ep_cap == 0))
        return QC_E_PARAM;
    c->p = *p;
    c->rng = qrng_seed(p->seed);
    qv_episode_start(c);
    return QC_OK;
}

int qv_init(qv_core *c, qs8 *v, qu8 *trace, qu16 *active, qu16 cap,
            qu16 *ep_s, qs16 *ep_r, qu16 ep_cap, qu16 n_states,
            const qv_params *p)
{
    int err;
    qu16 has_traces = (qu16)(trace && active ? cap : 0);
    qu16 has_episode = (qu16)(ep_s && ep_r ? ep_cap : 0);
    if (!c || !v)
        return QC_E_NULL;
    if (n_states == 0)
        return QC_E_SHAPE;
    /* refused whole: nothing is touched before every check has passed */
    err = qv_check_params(p);
    if (err)
        return err;
    if ((p->algo == QV_TDLAMBDA && !has_traces) || (p->algo == QV_MC && !has_episode))
        return QC_E_PARAM;
    c->t.value = v;
    c->t.trace = 0;
    c->t.active = 0;
    c->t.n_cells = n_states;
    c->t.n_active = 0;
    c->t.cap = 0;
    if (has_traces)
        qt_traces_init(&c->t, v, trace, active, cap, n_states);
    c->ep_s = ep_s;
    c->ep_r = ep_r;
    c->ep_cap = has_episode;
    c->n_states = n_states;
    c->ep_len = 0;
    c->have_prev = 0;
    c->prev_s = 0;
    return qv_set_params(c, p);
}

void qv_fill(qv_core *c, qs8 value)
{
    qu16 i;
    for (i = 0; i < c->n_states; i++)
        c->t.value[i] = value;
}

void qv_episode_start(qv_core *c)
{
    c->have_prev = 0;
    c->ep_len = 0;
    if (c->t.cap)
        qt_traces_clear(&c->t);
}

static qu32 draw(qv_core *c)
{
    return c->p.rounding == QC_ROUND_STOCHASTIC ? qrng_next(&c->rng) : 0;
}

/* The episode backwards, every visit: G in 1/128 LSB, kept within
 * +-QT_DELTA_MAX (a larger return saturates any value anyway). */
static void monte_carlo(qv_core *c)
{
    qs32 g = 0;
    qu16 i = c->ep_len, s;
    while (i-- > 0) {
        s = c->ep_s[i];
        /* the sum wraps in 32 bits (a long is 64 on a 64-bit host): cast it */
        g = qt_clamp_delta(qt_reward_term(c->ep_r[i], c->p.reward_shift) +
                           ((qs32)((qu32)((qu32)((qs32)c->p.gamma * g) + (qu32)G_BIAS) >> 7) -
                            (qs32)G_BIAS_SHIFTED));
        c->t.value[s] = qt_nudge(c->t.value[s],
                                 qt_clamp_delta(g - (qs32)c->t.value[s] * QC_GAMMA_ONE),
                                 c->p.alpha, QT_TRACE_ONE, c->p.rounding, draw(c));
    }
    c->ep_len = 0;
}

int qv_step(qv_core *c, qu16 s, qs16 r, qu8 terminal)
{
    qs32 delta;
    qu16 prev;
    if (!c)
        return QC_E_NULL;
    if (s >= c->n_states)
        return QC_E_STATE;
    if (c->have_prev) {
        prev = c->prev_s;
        if (c->p.algo == QV_MC) {
            if (c->ep_len >= c->ep_cap)
                return QT_E_FULL;
            c->ep_s[c->ep_len] = prev;
            c->ep_r[c->ep_len] = r;
            c->ep_len++;
            if (terminal)
                monte_carlo(c);
        } else {
            delta = qt_reward_term(r, c->p.reward_shift) -
                    (qs32)c->t.value[prev] * QC_GAMMA_ONE;
            if (!terminal)
                delta += (qs32)c->p.gamma * c->t.value[s];
            delta = qt_clamp_delta(delta);
            if (c->p.algo == QV_TD0) {
                c->t.value[prev] = qt_nudge(c->t.value[prev], delta, c->p.alpha,
                                            QT_TRACE_ONE, c->p.rounding, draw(c));
            } else {
                qt_traces_visit(&c->t, prev, c->p.trace_kind);
                qt_traces_apply(&c->t, delta, c->p.alpha,
                                terminal ? 0 : (qu16)((qu16)c->p.gamma * c->p.lambda),
                                c->p.rounding, &c->rng);
            }
        }
    }
    if (terminal) {
        qv_episode_start(c);
        return QC_OK;
    }
    c->prev_s = s;
    c->have_prev = 1;
    return QC_OK;
}
