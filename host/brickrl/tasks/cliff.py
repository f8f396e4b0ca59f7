"""Cliff walking (Sutton and Barto, Example 6.6), vectorised over runs.

4 x 12 grid, start bottom-left, goal bottom-right, the cliff between them:
-1 a step, -100 and back to the start for stepping into the cliff. Used by
the benchmark and as the built-in training task.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

ROWS, COLS = 4, 12
N_STATES, N_ACTIONS = ROWS * COLS, 4
START, GOAL = (ROWS - 1) * COLS, ROWS * COLS - 1
UP, RIGHT, DOWN, LEFT = 0, 1, 2, 3
ACTION_NAMES = {UP: "up", RIGHT: "right", DOWN: "down", LEFT: "left"}
_DR = np.array([-1, 0, 1, 0])
_DC = np.array([0, 1, 0, -1])

IntArray = npt.NDArray[np.int64]


def move(s: IntArray, a: IntArray) -> tuple[IntArray, IntArray]:
    """Next states and rewards for every run."""
    r, c = np.divmod(s, COLS)
    r = np.clip(r + _DR[a], 0, ROWS - 1)
    c = np.clip(c + _DC[a], 0, COLS - 1)
    s2 = r * COLS + c
    cliff = (r == ROWS - 1) & (c > 0) & (c < COLS - 1)
    return np.where(cliff, START, s2), np.where(cliff, -100, -1)


# A learner: step(states, rewards, terminal) -> actions (-1 where terminal),
# and episode_start() is implied by a terminal step.
StepFn = Callable[[IntArray, IntArray, npt.NDArray[np.bool_]], IntArray]


@dataclass
class Curve:
    returns: npt.NDArray[np.float64]  # (runs, episodes) online return per episode
    steps: int  # environment steps taken by the slowest run

    def mean_return(self, first: int, last: int) -> float:
        """Mean over runs of episodes first..last (1-based, inclusive)."""
        return float(self.returns[:, first - 1 : last].mean())


def run_episodes(step: StepFn, runs: int, episodes: int, max_steps: int = 10_000_000) -> Curve:
    """Drive `runs` independent learners until each finished `episodes`."""
    s = np.full(runs, START, dtype=np.int64)
    rew = np.zeros(runs, dtype=np.int64)
    term = np.zeros(runs, dtype=bool)
    ep = np.zeros(runs, dtype=np.int64)
    ret = np.zeros(runs, dtype=np.int64)
    out = np.full((runs, episodes), np.nan)  # nan: episode never finished
    idx = np.arange(runs)
    n = 0
    while ep.min() < episodes and n < max_steps:
        a = step(s, rew, term)
        n += 1
        # Runs that just ended an episode restart at the start, no reward.
        restart = term
        s = np.where(restart, START, s)
        rew = np.zeros(runs, dtype=np.int64)
        live = ~restart
        s2, r = move(s, np.where(live, a, 0))
        s = np.where(live, s2, s)
        rew = np.where(live, r, 0)
        ret += rew
        term = live & (s == GOAL)
        done = term & (ep < episodes)
        out[idx[done], ep[done]] = ret[done]
        ep += term
        ret[term] = 0
    return Curve(out, n)


class FloatLearner:
    """float64 reference: epsilon-greedy with random tie-break."""

    def __init__(self, runs: int, algo: str, alpha: float, epsilon: float, gamma: float, seed: int) -> None:
        self.q = np.zeros((runs, N_STATES, N_ACTIONS))
        self.algo, self.alpha, self.eps, self.gamma = algo, alpha, epsilon, gamma
        self.rng = np.random.default_rng(seed)
        self.prev_s = np.zeros(runs, dtype=np.int64)
        self.prev_a = np.zeros(runs, dtype=np.int64)
        self.have = np.zeros(runs, dtype=bool)
        self.idx = np.arange(runs)

    def _select(self, s: IntArray) -> IntArray:
        q = self.q[self.idx, s]
        best = q == q.max(axis=1, keepdims=True)
        noise = self.rng.random(q.shape) * best
        greedy = noise.argmax(axis=1)
        rand = self.rng.integers(0, N_ACTIONS, len(s))
        return np.where(self.rng.random(len(s)) < self.eps, rand, greedy)

    def step(self, s: IntArray, r: IntArray, term: npt.NDArray[np.bool_]) -> IntArray:
        a = self._select(s)
        i, ps, pa = self.idx, self.prev_s, self.prev_a
        nxt = a if self.algo == "sarsa" else self.q[i, s].argmax(axis=1)
        boot = np.where(term, 0.0, self.q[i, s, nxt])
        upd = self.alpha * (r + self.gamma * boot - self.q[i, ps, pa])
        self.q[i, ps, pa] += np.where(self.have, upd, 0.0)
        live = ~term
        self.prev_s, self.prev_a, self.have = s, a, live
        return np.where(live, a, -1)


def greedy_path(q: npt.NDArray[np.number], limit: int = 100) -> list[int]:
    """States visited by the greedy policy of one table from the start."""
    s, path = START, [START]
    for _ in range(limit):
        a = int(np.argmax(q[s]))
        s2, _ = move(np.array([s]), np.array([a]))
        s = int(s2[0])
        path.append(s)
        if s == GOAL:
            break
    return path
