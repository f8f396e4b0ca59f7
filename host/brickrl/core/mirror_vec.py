"""Many independent learners at once, each bit-exact with the C core.

Learner i of a VecQCore behaves exactly like QCore(params_i) fed learner i's
transitions: the PRNG draws happen under the same conditions, masked per
learner. Algorithm and rounding are shared by the batch; alpha, gamma,
epsilon and seed may differ per learner.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from brickrl.core import fixedpoint as fp

U32 = np.uint32
IntArray = npt.NDArray[np.int64]


def _xorshift(x: npt.NDArray[np.uint32]) -> npt.NDArray[np.uint32]:
    x = x ^ (x << U32(13))
    x = x ^ (x >> U32(17))
    return x ^ (x << U32(5))


class VecQCore:
    def __init__(
        self,
        n_learners: int,
        n_states: int,
        n_actions: int,
        algo: int = fp.QLEARN,
        rounding: int = fp.ROUND_FLOOR,
        alpha: int | npt.ArrayLike = 115,
        gamma: int | npt.ArrayLike = fp.GAMMA_ONE,
        epsilon: int | npt.ArrayLike = 38,
        seed: int | npt.ArrayLike = 1,
    ) -> None:
        if not (1 <= n_states <= 255 and 1 <= n_actions <= 255):
            raise fp.CoreError(fp.E_SHAPE, f"shape {n_states}x{n_actions}")
        b = n_learners
        self.alpha = np.broadcast_to(np.asarray(alpha, dtype=np.int64), (b,)).copy()
        self.gamma = np.broadcast_to(np.asarray(gamma, dtype=np.int64), (b,)).copy()
        self.epsilon = np.broadcast_to(np.asarray(epsilon, dtype=np.int64), (b,)).copy()
        seeds = np.broadcast_to(np.asarray(seed, dtype=np.int64), (b,)).copy()
        for i in range(b):
            p = fp.Params(
                algo, rounding, int(self.alpha[i]), int(self.gamma[i]), int(self.epsilon[i]), int(seeds[i])
            )
            if p.check():
                raise fp.CoreError(p.check(), f"learner {i}: {p.describe()}")
        self.algo, self.rounding = algo, rounding
        if algo == fp.SEED:
            self.gamma[:] = fp.GAMMA_ONE
        self.n, self.n_states, self.n_actions = b, n_states, n_actions
        self.q = np.zeros((b, n_states, n_actions), dtype=np.int8)
        rng = (seeds & 0xFFFFFFFF).astype(U32)
        rng[rng == 0] = U32(fp.RNG_ZERO_SEED)
        self.rng = rng
        self.have_prev = np.zeros(b, dtype=bool)
        self.prev_s = np.zeros(b, dtype=np.int64)
        self.prev_a = np.zeros(b, dtype=np.int64)
        self._idx = np.arange(b)

    def _draw(self, mask: npt.NDArray[np.bool_]) -> npt.NDArray[np.uint32]:
        new = _xorshift(self.rng)
        self.rng = np.where(mask, new, self.rng)
        return new

    def greedy(self, s: IntArray) -> IntArray:
        # argmax returns the first maximum: the core's lowest-index tie-break.
        return np.argmax(self.q[self._idx, s], axis=1).astype(np.int64)

    def select(self, s: IntArray, mask: npt.NDArray[np.bool_]) -> tuple[IntArray, npt.NDArray[np.bool_]]:
        r = self._draw(mask)
        explore = mask & ((r >> U32(24)).astype(np.int64) < self.epsilon)
        rand_a = ((self._draw(explore) >> U32(16)).astype(np.int64) * self.n_actions) >> 16
        # Greedy with ties broken by a draw, only where there is a tie.
        row = self.q[self._idx, s]
        is_top = row == row.max(axis=1, keepdims=True)
        ties = is_top.sum(axis=1)
        tie_draw = self._draw(mask & ~explore & (ties > 1))
        k = ((tie_draw >> U32(16)).astype(np.int64) * ties) >> 16
        k = np.where(ties > 1, k, 0)
        rank = np.cumsum(is_top, axis=1) - 1
        greedy = np.argmax(is_top & (rank == k[:, None]), axis=1)
        return np.where(explore, rand_a, greedy), explore

    def update(
        self,
        s: IntArray,
        a: IntArray,
        r: IntArray,
        s2: IntArray,
        a2: IntArray,
        terminal: npt.NDArray[np.bool_],
        mask: npt.NDArray[np.bool_],
    ) -> None:
        i = self._idx
        a_next = a2 if self.algo == fp.SARSA else self.greedy(s2)
        boot = np.where(terminal, 0, self.q[i, s2, a_next].astype(np.int64))
        cur = self.q[i, s, a].astype(np.int64)
        delta = r * fp.GAMMA_ONE + self.gamma * boot - cur * fp.GAMMA_ONE
        scaled = self.alpha * delta
        if self.rounding == fp.ROUND_HALF_UP:
            scaled = scaled + (1 << (fp.FRAC_BITS - 1))
        elif self.rounding == fp.ROUND_STOCHASTIC:
            scaled = scaled + (self._draw(mask) >> U32(32 - fp.FRAC_BITS)).astype(np.int64)
        new = np.clip(cur + (scaled >> fp.FRAC_BITS), fp.Q_MIN, fp.Q_MAX).astype(np.int8)
        self.q[i[mask], s[mask], a[mask]] = new[mask]

    def step(
        self,
        s: npt.ArrayLike,
        r: npt.ArrayLike,
        terminal: npt.ArrayLike | None = None,
        active: npt.ArrayLike | None = None,
    ) -> tuple[IntArray, npt.NDArray[np.bool_]]:
        """One agent step for every learner; action -1 where terminal. Where
        `active` is False the learner is not stepped at all (no draw, no
        update, its previous transition kept: the reflex task's script)."""
        s = np.asarray(s, dtype=np.int64)
        r = np.asarray(r, dtype=np.int64)
        term = np.zeros(self.n, dtype=bool) if terminal is None else np.asarray(terminal, dtype=bool)
        if np.any((s < 0) | (s >= self.n_states)):
            raise fp.CoreError(fp.E_STATE, f"states {s[(s < 0) | (s >= self.n_states)][:4]}")
        if np.any((r < fp.Q_MIN) | (r > fp.Q_MAX)):
            raise fp.CoreError(fp.E_PARAM, "reward outside int8")
        act = np.ones(self.n, dtype=bool) if active is None else np.asarray(active, dtype=bool)
        live = ~term & act
        learn = self.have_prev & act
        if self.algo == fp.SARSA:
            a, explored = self.select(s, live)
            self.update(self.prev_s, self.prev_a, r, s, np.where(live, a, 0), term, learn)
        else:
            self.update(self.prev_s, self.prev_a, r, s, np.zeros_like(s), term, learn)
            a, explored = self.select(s, live)
        self.prev_s = np.where(live, s, self.prev_s)
        self.prev_a = np.where(live, a, self.prev_a)
        self.have_prev = np.where(act, live, self.have_prev)
        return np.where(live, a, -1), explored & live
