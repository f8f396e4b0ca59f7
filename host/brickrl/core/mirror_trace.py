"""A bit-exact Python twin of firmware/core/qtrace.c and qvalue.c.

Eligibility traces (a byte table of the same shape as the values, 1.0 = 64,
and the list of cells whose trace is not 0), SARSA(lambda) and Watkins's
Q(lambda) on int8 Q tables, and TD(0), every-visit Monte Carlo and
TD(lambda) on int8 state values; rewards are int16 scaled by 2^shift.
tests/test_traces_vs_c.py proves it gives the C core's bytes.
"""

from __future__ import annotations

from dataclasses import dataclass

from brickrl.core import fixedpoint as fp
from brickrl.core.rng import next_state, seed_state

# qtrace.h / qvalue.h
SARSA_LAMBDA = 0
WATKINS = 1
TRACE_ALGO_NAMES = {SARSA_LAMBDA: "sarsa-lambda", WATKINS: "watkins"}
TD0 = 0
MC = 1
TD_LAMBDA = 2
VALUE_ALGO_NAMES = {TD0: "td0", MC: "mc", TD_LAMBDA: "td-lambda"}
ACCUMULATE = 0
REPLACE = 1
KIND_NAMES = {ACCUMULATE: "accumulate", REPLACE: "replace"}
TRACE_ONE = 64
LAMBDA_ONE = 128
SHIFT_MIN, SHIFT_MAX = -7, 7
DELTA_MAX = 65536
E_FULL = 6

_NUDGE_BITS = 21
_GL_BITS = 14
_GL_MASK = (1 << _GL_BITS) - 1


def _sat8(v: int) -> int:
    return 127 if v > 127 else -128 if v < -128 else v


def nudge(v: int, delta: int, alpha: int, trace: int, rounding: int, draw: int) -> int:
    """v + round(alpha * delta * trace / 64) in LSB, saturated (qt_nudge)."""
    if rounding == fp.ROUND_STOCHASTIC:
        off = (draw >> 14) << 3
    elif rounding == fp.ROUND_HALF_UP:
        off = 1 << (_NUDGE_BITS - 1)
    else:
        off = 0
    # Python's >> floors; C rounds magnitude and sign to the same result.
    return _sat8(v + ((delta * alpha * trace + off) >> _NUDGE_BITS))


def reward_term(r: int, shift: int) -> int:
    """The reward in 1/128 LSB."""
    return r << (7 + shift)


def clamp_delta(d: int) -> int:
    return DELTA_MAX if d > DELTA_MAX else -DELTA_MAX if d < -DELTA_MAX else d


def check_common(rounding: int, gamma: int, lam: int, kind: int, shift: int) -> int:
    ok = (
        0 <= rounding < len(fp.ROUND_NAMES)
        and 0 <= gamma <= fp.GAMMA_ONE
        and 0 <= lam <= LAMBDA_ONE
        and 0 <= kind < len(KIND_NAMES)
        and SHIFT_MIN <= shift <= SHIFT_MAX
    )
    return fp.OK if ok else fp.E_PARAM


class Rng:
    def __init__(self, seed: int) -> None:
        self.state = seed_state(seed)

    def draw(self) -> int:
        self.state = next_state(self.state)
        return self.state


class Traces:
    """qt_traces: values, traces and the list of non-zero traces."""

    def __init__(self, value: list[int], cap: int) -> None:
        self.value = value
        self.trace = [0] * len(value)
        self.active: list[int] = []
        self.cap = cap

    def clear(self) -> None:
        for c in self.active:
            self.trace[c] = 0
        self.active = []

    def visit(self, c: int, kind: int) -> None:
        e = self.trace[c]
        if e == 0:
            if len(self.active) < self.cap:
                self.active.append(c)
            else:
                tr, act = self.trace, self.active
                k = 0
                for i in range(1, len(act)):
                    if tr[act[i]] < tr[act[k]]:
                        k = i
                tr[act[k]] = 0
                act[k] = c
        if kind == REPLACE:
            self.trace[c] = TRACE_ONE
        else:
            self.trace[c] = 255 if e > 255 - TRACE_ONE else e + TRACE_ONE

    def apply(self, delta: int, alpha: int, gl: int, rounding: int, rng: Rng) -> None:
        stoch = rounding == fp.ROUND_STOCHASTIC
        act, tr, val = self.active, self.trace, self.value
        i = 0
        draw = 0
        while i < len(act):
            c = act[i]
            if stoch:
                draw = rng.draw()
            val[c] = nudge(val[c], delta, alpha, tr[c], rounding, draw)
            e = (tr[c] * gl + ((draw & _GL_MASK) if stoch else 0)) >> _GL_BITS
            tr[c] = e
            if e == 0:
                last = act.pop()
                if i < len(act):
                    act[i] = last
            else:
                i += 1


@dataclass(frozen=True)
class TraceParams:
    """qt_params."""

    algo: int = WATKINS
    rounding: int = fp.ROUND_STOCHASTIC
    alpha: int = 102  # 0.398, the lecture's 0.4
    gamma: int = 127  # 0.992, the lecture's 0.99
    epsilon: int = 26
    lam: int = 115  # 0.898, the lecture's 0.9
    kind: int = ACCUMULATE
    shift: int = 0
    seed: int = 1

    def check(self) -> int:
        if not 0 <= self.algo < len(TRACE_ALGO_NAMES):
            return fp.E_PARAM
        if not (0 <= self.alpha <= 255 and 0 <= self.epsilon <= 255 and 0 <= self.seed <= 0xFFFFFFFF):
            return fp.E_PARAM
        return check_common(self.rounding, self.gamma, self.lam, self.kind, self.shift)


class TraceCore:
    """qt_core: SARSA(lambda) or Watkins's Q(lambda) on an int8 Q table."""

    def __init__(self, n_states: int, n_actions: int, cap: int, params: TraceParams) -> None:
        if not (1 <= n_states <= 0xFFFF and 1 <= n_actions <= 255 and n_states * n_actions <= 0xFFFF):
            raise fp.CoreError(fp.E_SHAPE, f"shape {n_states}x{n_actions}")
        if not 1 <= cap <= 0xFFFF:
            raise fp.CoreError(fp.E_SHAPE, f"trace list of {cap}")
        err = params.check()
        if err:
            raise fp.CoreError(err, str(params))
        self.n_states, self.n_actions = n_states, n_actions
        self.t = Traces([0] * (n_states * n_actions), cap)
        self.have_prev = False
        self.prev_s = self.prev_a = 0
        self.set_params(params)

    @property
    def q(self) -> list[int]:
        return self.t.value

    def set_params(self, params: TraceParams) -> None:
        err = params.check()
        if err:
            raise fp.CoreError(err, str(params))
        self.p = params
        self.rng = Rng(params.seed)
        self.t.clear()

    def table_bytes(self) -> bytes:
        return bytes(v & 0xFF for v in self.t.value)

    def trace_bytes(self) -> bytes:
        return bytes(self.t.trace)

    def load_table(self, data: bytes) -> None:
        if len(data) != len(self.t.value):
            raise fp.CoreError(fp.E_SHAPE, f"table of {len(data)} bytes")
        self.t.value[:] = [b - 256 if b > 127 else b for b in data]

    def episode_start(self) -> None:
        self.have_prev = False
        self.t.clear()

    def greedy(self, s: int) -> int:
        na = self.n_actions
        row = self.t.value[s * na : (s + 1) * na]
        best = 0
        for a in range(1, na):
            if row[a] > row[best]:
                best = a
        return best

    def _below(self, n: int) -> int:
        return ((self.rng.draw() >> 16) * n) >> 16

    def select(self, s: int) -> tuple[int, bool]:
        if not 0 <= s < self.n_states:
            raise fp.CoreError(fp.E_STATE, f"state {s}")
        if (self.rng.draw() >> 24) < self.p.epsilon:
            return self._below(self.n_actions), True
        na = self.n_actions
        row = self.t.value[s * na : (s + 1) * na]
        top = max(row)
        best = [a for a, v in enumerate(row) if v == top]
        return (best[0] if len(best) == 1 else best[self._below(len(best))]), False

    def _learn(self, r: int, s: int, a2: int, terminal: bool) -> None:
        na, p, val = self.n_actions, self.p, self.t.value
        cell = self.prev_s * na + self.prev_a
        delta = reward_term(r, p.shift) - val[cell] * fp.GAMMA_ONE
        gl = 0
        if not terminal:
            row = val[s * na : (s + 1) * na]
            if p.algo == SARSA_LAMBDA:
                delta += p.gamma * row[a2]
                gl = p.gamma * p.lam
            else:
                best = max(row)
                delta += p.gamma * best
                if row[a2] == best:
                    gl = p.gamma * p.lam
        self.t.visit(cell, p.kind)
        self.t.apply(clamp_delta(delta), p.alpha, gl, p.rounding, self.rng)

    def step(self, s: int, r: int, terminal: bool = False) -> tuple[int, bool] | None:
        if not 0 <= s < self.n_states:
            raise fp.CoreError(fp.E_STATE, f"state {s}")
        if terminal:
            if self.have_prev:
                self._learn(r, s, 0, True)
            self.episode_start()
            return None
        a, explored = self.select(s)
        if self.have_prev:
            self._learn(r, s, a, False)
        self.prev_s, self.prev_a, self.have_prev = s, a, True
        return a, explored


@dataclass(frozen=True)
class ValueParams:
    """qv_params."""

    algo: int = TD0
    rounding: int = fp.ROUND_STOCHASTIC
    alpha: int = 26
    gamma: int = fp.GAMMA_ONE
    lam: int = 0
    kind: int = ACCUMULATE
    shift: int = 0
    seed: int = 1

    def check(self) -> int:
        if not 0 <= self.algo < len(VALUE_ALGO_NAMES):
            return fp.E_PARAM
        if not (0 <= self.alpha <= 255 and 0 <= self.seed <= 0xFFFFFFFF):
            return fp.E_PARAM
        return check_common(self.rounding, self.gamma, self.lam, self.kind, self.shift)


class ValueCore:
    """qv_core: TD(0), Monte Carlo or TD(lambda) on int8 state values."""

    def __init__(self, n_states: int, params: ValueParams, cap: int = 0, ep_cap: int = 0) -> None:
        if not 1 <= n_states <= 0xFFFF:
            raise fp.CoreError(fp.E_SHAPE, f"{n_states} states")
        self.n_states = n_states
        self.t = Traces([0] * n_states, cap)
        self.ep_cap = ep_cap
        self.ep: list[tuple[int, int]] = []
        self.have_prev = False
        self.prev_s = 0
        self.set_params(params)

    @property
    def v(self) -> list[int]:
        return self.t.value

    def set_params(self, params: ValueParams) -> None:
        err = params.check()
        if err:
            raise fp.CoreError(err, str(params))
        if (params.algo == TD_LAMBDA and self.t.cap == 0) or (params.algo == MC and self.ep_cap == 0):
            raise fp.CoreError(fp.E_PARAM, "no memory for this rule")
        self.p = params
        self.rng = Rng(params.seed)
        self.episode_start()

    def fill(self, value: int) -> None:
        self.t.value[:] = [value] * self.n_states

    def table_bytes(self) -> bytes:
        return bytes(v & 0xFF for v in self.t.value)

    def trace_bytes(self) -> bytes:
        return bytes(self.t.trace)

    def episode_start(self) -> None:
        self.have_prev = False
        self.ep = []
        self.t.clear()

    def _draw(self) -> int:
        return self.rng.draw() if self.p.rounding == fp.ROUND_STOCHASTIC else 0

    def _monte_carlo(self) -> None:
        p, val = self.p, self.t.value
        g = 0
        for s, r in reversed(self.ep):
            g = clamp_delta(reward_term(r, p.shift) + ((p.gamma * g) >> 7))
            val[s] = nudge(
                val[s], clamp_delta(g - val[s] * fp.GAMMA_ONE), p.alpha, TRACE_ONE, p.rounding, self._draw()
            )
        self.ep = []

    def step(self, s: int, r: int, terminal: bool = False) -> None:
        if not 0 <= s < self.n_states:
            raise fp.CoreError(fp.E_STATE, f"state {s}")
        p, val = self.p, self.t.value
        if self.have_prev:
            prev = self.prev_s
            if p.algo == MC:
                if len(self.ep) >= self.ep_cap:
                    raise fp.CoreError(E_FULL, "episode buffer full")
                self.ep.append((prev, r))
                if terminal:
                    self._monte_carlo()
            else:
                delta = reward_term(r, p.shift) - val[prev] * fp.GAMMA_ONE
                if not terminal:
                    delta += p.gamma * val[s]
                delta = clamp_delta(delta)
                if p.algo == TD0:
                    val[prev] = nudge(val[prev], delta, p.alpha, TRACE_ONE, p.rounding, self._draw())
                else:
                    self.t.visit(prev, p.kind)
                    self.t.apply(delta, p.alpha, 0 if terminal else p.gamma * p.lam, p.rounding, self.rng)
        if terminal:
            self.episode_start()
            return
        self.prev_s, self.have_prev = s, True
