"""A bit-exact Python twin of firmware/core/qcore.c.

Same table bytes, same actions and the same PRNG stream as the C core for
the same parameters, seed and transitions (proved by tests/test_mirror_vs_c.py).
"""

from __future__ import annotations

from brickrl.core import fixedpoint as fp
from brickrl.core.rng import next_state, seed_state


def _saturate(v: int) -> int:
    return fp.Q_MAX if v > fp.Q_MAX else fp.Q_MIN if v < fp.Q_MIN else v


class QCore:
    """One learner: a table of n_states x n_actions signed bytes."""

    def __init__(self, n_states: int, n_actions: int, params: fp.Params) -> None:
        if not (1 <= n_states <= 255 and 1 <= n_actions <= 255):
            raise fp.CoreError(fp.E_SHAPE, f"shape {n_states}x{n_actions}")
        self.n_states = n_states
        self.n_actions = n_actions
        self.q = [0] * (n_states * n_actions)
        self.set_params(params)
        self.have_prev = False
        self.prev_s = 0
        self.prev_a = 0

    def set_params(self, params: fp.Params) -> None:
        err = params.check()
        if err:
            raise fp.CoreError(err, params.describe())
        self.p = params
        self.rng = seed_state(params.seed)

    def table_bytes(self) -> bytes:
        return bytes(v & 0xFF for v in self.q)

    def load_table(self, data: bytes) -> None:
        if len(data) != len(self.q):
            raise fp.CoreError(fp.E_SHAPE, f"table of {len(data)} bytes for {len(self.q)} cells")
        self.q = [b - 256 if b > 127 else b for b in data]

    def episode_start(self) -> None:
        self.have_prev = False

    def _draw(self) -> int:
        self.rng = next_state(self.rng)
        return self.rng

    def greedy(self, s: int) -> int:
        row = self.q[s * self.n_actions : (s + 1) * self.n_actions]
        best = 0
        for a in range(1, self.n_actions):
            if row[a] > row[best]:
                best = a
        return best

    def _check_state(self, s: int) -> None:
        if not 0 <= s < self.n_states:
            raise fp.CoreError(fp.E_STATE, f"state {s}")

    def _draw_below(self, n: int) -> int:
        return ((self._draw() >> 16) * n) >> 16

    def _pick_greedy(self, s: int) -> int:
        row = self.q[s * self.n_actions : (s + 1) * self.n_actions]
        top = max(row)
        best = [a for a, v in enumerate(row) if v == top]
        return best[0] if len(best) == 1 else best[self._draw_below(len(best))]

    def select(self, s: int) -> tuple[int, bool]:
        self._check_state(s)
        if (self._draw() >> 24) < self.p.epsilon:
            return self._draw_below(self.n_actions), True
        return self._pick_greedy(s), False

    def update(self, s: int, a: int, r: int, s2: int, a2: int = 0, terminal: bool = False) -> None:
        self._check_state(s)
        self._check_state(s2)
        if not (0 <= a < self.n_actions and 0 <= a2 < self.n_actions):
            raise fp.CoreError(fp.E_ACTION, f"action {a}/{a2}")
        if not fp.Q_MIN <= r <= fp.Q_MAX:
            raise fp.CoreError(fp.E_PARAM, f"reward {r} outside int8")
        cell = s * self.n_actions + a
        gamma = fp.GAMMA_ONE if self.p.algo == fp.SEED else self.p.gamma
        boot = 0
        if not terminal:
            a_next = a2 if self.p.algo == fp.SARSA else self.greedy(s2)
            boot = self.q[s2 * self.n_actions + a_next]
        delta = r * fp.GAMMA_ONE + gamma * boot - self.q[cell] * fp.GAMMA_ONE
        scaled = self.p.alpha * delta
        if self.p.rounding == fp.ROUND_HALF_UP:
            scaled += 1 << (fp.FRAC_BITS - 1)
        elif self.p.rounding == fp.ROUND_STOCHASTIC:
            scaled += self._draw() >> (32 - fp.FRAC_BITS)
        self.q[cell] = _saturate(self.q[cell] + (scaled >> fp.FRAC_BITS))

    def step(self, s: int, r: int, terminal: bool = False) -> tuple[int, bool] | None:
        """Learn from the previous transition, then act (None when terminal)."""
        self._check_state(s)
        if terminal:
            if self.have_prev:
                self.update(self.prev_s, self.prev_a, r, s, 0, True)
            self.have_prev = False
            return None
        if self.p.algo == fp.SARSA:
            a, explored = self.select(s)
            if self.have_prev:
                self.update(self.prev_s, self.prev_a, r, s, a)
        else:
            if self.have_prev:
                self.update(self.prev_s, self.prev_a, r, s)
            a, explored = self.select(s)
        self.prev_s, self.prev_a, self.have_prev = s, a, True
        return a, explored
