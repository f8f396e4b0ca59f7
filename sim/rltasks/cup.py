"""Ball in a cup, as the lecture (Nemec, "Reinforcement learning in robotics",
shared/seeds) gives it: a hand on a rail, a ball on a rope below it; the
hand's acceleration is the action; swing the ball up to the cup above the
hand, arriving slowly. Vectorised over runs. The physics and every
constant are in sim/rltasks/README.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]

ACTIONS = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])  # the lecture's accelerations, in units of a_unit
N_ACTIONS = len(ACTIONS)
# State boxes (the lecture's): hand position 2, hand velocity 3, rope angle 19 (0:20:360 degrees,
# both ends kept), angular velocity 3.
X_SPLIT = 0.3
XD_CENTRES = np.array([-1.0, 0.0, 1.0])
TH_STEP_DEG = 20
N_THETA = 360 // TH_STEP_DEG + 1
THD_CENTRES = np.array([-1.5, 0.0, 1.5])
N_STATES = 2 * 3 * N_THETA * 3  # 342


@dataclass(frozen=True)
class CupConfig:
    rope: float = 0.3  # m, pivot (hand) to ball
    g: float = 9.81
    damping: float = 0.05  # 1/s, on the rope angle
    a_unit: float = 4.0  # m/s^2 for action 1
    dt: float = 0.01  # integration step, s
    substeps: int = 5  # control period = 0.05 s
    rail: tuple[float, float] = (-0.05, 0.65)  # leave it and the episode ends
    x0: float = 0.3
    target: float = np.pi  # D1: the cup, straight above the hand
    # "near D1 at low angular velocity" is the one box the learner can see there: the 180-degree
    # angle box (half-width 10 degrees) and the middle angular-velocity box (nearest 0 of -1.5, 0, 1.5)
    target_width: float = float(np.radians(TH_STEP_DEG / 2))  # rad, 0.1745
    target_speed: float = float(THD_CENTRES[2] / 2)  # rad/s, 0.75
    th0_spread: float = 0.0  # rad; the ball starts hanging at rest (uniform in +-th0_spread)
    max_steps: int = 400  # 20 s, then the episode is cut (not a terminal state)


def epsilon_at(episode: npt.ArrayLike, start: float = 0.05, over: int = 600) -> FloatArray:
    """The exploration schedule (the lecture gives no epsilon): from `start`
    down linearly to 0 at episode `over` (0-based), then greedy."""
    e = np.asarray(episode, dtype=np.float64)
    return start * np.clip(1.0 - e / over, 0.0, 1.0)


def box(x: FloatArray, xd: FloatArray, th: FloatArray, thd: FloatArray) -> IntArray:
    """The state index 0..341 of each run (nearest box centre, as the lecture's x2, x3, x4)."""
    bx = (x >= X_SPLIT).astype(np.int64)
    bxd = np.abs(xd[:, None] - XD_CENTRES[None, :]).argmin(axis=1)
    deg = np.degrees(np.mod(th, 2 * np.pi))
    bth = np.clip(np.rint(deg / TH_STEP_DEG).astype(np.int64), 0, N_THETA - 1)
    bthd = np.abs(thd[:, None] - THD_CENTRES[None, :]).argmin(axis=1)
    return ((bx * 3 + bxd) * N_THETA + bth) * 3 + bthd


def wrap(th: FloatArray) -> FloatArray:
    """The angle in (-pi, pi], 0 hanging straight down."""
    return np.pi - np.mod(np.pi - th, 2 * np.pi)


class Cup:
    """`runs` hands and balls; reset() and step() act on all of them."""

    def __init__(self, runs: int, cfg: CupConfig | None = None, seed: int = 0) -> None:
        self.cfg = cfg or CupConfig()
        self.runs = runs
        self.rng = np.random.default_rng(seed)
        self.x = np.zeros(runs)
        self.xd = np.zeros(runs)
        self.th = np.zeros(runs)
        self.thd = np.zeros(runs)
        self.t = np.zeros(runs, dtype=np.int64)
        self.reset(np.ones(runs, dtype=bool))

    def reset(self, which: BoolArray) -> None:
        """Hand still at x0, ball hanging (at rest, or within th0_spread)."""
        n = int(which.sum())
        self.x[which] = self.cfg.x0
        self.xd[which] = 0.0
        sp = self.cfg.th0_spread
        self.th[which] = self.rng.uniform(-sp, sp, n) if sp > 0 else 0.0
        self.thd[which] = 0.0
        self.t[which] = 0

    def state(self) -> IntArray:
        return box(self.x, self.xd, self.th, self.thd)

    def step(self, action: IntArray) -> tuple[FloatArray, BoolArray, BoolArray, BoolArray]:
        """Reward, terminal (left the rail or caught), caught, cut (time limit).
        The rail and the cup are checked at every integration step, not only
        at the control instants: the cup catches the ball whenever it is there
        (the run then stays as it was caught)."""
        c = self.cfg
        a = ACTIONS[action] * c.a_unit
        off = np.zeros(self.runs, dtype=bool)
        caught = np.zeros(self.runs, dtype=bool)
        for _ in range(c.substeps):
            live = ~(off | caught)
            # semi-implicit Euler: the hand, then the rope angle in the hand's frame
            self.xd += np.where(live, a * c.dt, 0.0)
            self.x += np.where(live, self.xd * c.dt, 0.0)
            thdd = -(c.g / c.rope) * np.sin(self.th) - (a / c.rope) * np.cos(self.th) - c.damping * self.thd
            self.thd += np.where(live, thdd * c.dt, 0.0)
            self.th += np.where(live, self.thd * c.dt, 0.0)
            w = wrap(self.th)
            off |= live & ((self.x > c.rail[1]) | (self.x < c.rail[0]))
            caught |= (
                live
                & ~off
                & (np.abs(np.abs(w) - c.target) < c.target_width)
                & (np.abs(self.thd) < c.target_speed)
            )
        self.t += 1
        w = wrap(self.th)
        # the lecture: -500 - 5|x_dot| off the rail, 1000 in the cup, theta^2 otherwise
        r = np.where(off, -500.0 - 5.0 * np.abs(self.xd), np.where(caught, 1000.0, w * w))
        terminal = off | caught
        cut = ~terminal & (self.t >= c.max_steps)
        return r, terminal, caught, cut


class FloatQLambda:
    """float64 Watkins's Q(lambda), replacing traces, epsilon-greedy with
    random tie-break, vectorised over runs (the int8 core's rule in floats).
    `eps` may be set to one epsilon per run between steps (a schedule)."""

    def __init__(
        self,
        runs: int,
        alpha: float,
        gamma: float,
        lam: float,
        epsilon: float,
        seed: int,
        n_states: int = N_STATES,
        n_actions: int = N_ACTIONS,
        sarsa: bool = False,
    ) -> None:
        self.q = np.zeros((runs, n_states, n_actions))
        self.e = np.zeros_like(self.q)
        self.alpha, self.gamma, self.lam, self.eps = alpha, gamma, lam, epsilon
        self.sarsa = sarsa
        self.rng = np.random.default_rng(seed)
        self.idx = np.arange(runs)
        self.prev_s = np.zeros(runs, dtype=np.int64)
        self.prev_a = np.zeros(runs, dtype=np.int64)
        self.have = np.zeros(runs, dtype=bool)

    def _select(self, s: IntArray) -> IntArray:
        q = self.q[self.idx, s]
        best = q == q.max(axis=1, keepdims=True)
        greedy = (self.rng.random(q.shape) * best).argmax(axis=1)
        rand = self.rng.integers(0, q.shape[1], len(s))
        return np.where(self.rng.random(len(s)) < self.eps, rand, greedy)

    def step(self, s: IntArray, r: FloatArray, terminal: BoolArray) -> IntArray:
        """As qt_step for every run: learn from (prev, r, s), choose (-1 where terminal)."""
        i = self.idx
        a = self._select(s)
        row = self.q[i, s]
        best = row.max(axis=1)
        boot = row[i, a] if self.sarsa else best
        delta = r + np.where(terminal, 0.0, self.gamma * boot) - self.q[i, self.prev_s, self.prev_a]
        delta = np.where(self.have, delta, 0.0)
        self.e[i[self.have], self.prev_s[self.have], self.prev_a[self.have]] = 1.0
        self.q += self.alpha * delta[:, None, None] * self.e
        keep = self.sarsa | (row[i, a] == best)
        decay = np.where(terminal | ~keep, 0.0, self.gamma * self.lam)
        self.e *= decay[:, None, None]
        self.prev_s, self.prev_a = s, a
        self.have = ~terminal
        return np.where(terminal, -1, a)

    def episode_start(self, which: BoolArray) -> None:
        self.have[which] = False
        self.e[which] = 0.0


@dataclass
class CupCurve:
    returns: FloatArray  # (runs, episodes) the lecture's rewards summed
    caught: BoolArray  # (runs, episodes)
    steps: npt.NDArray[np.int64]  # (runs, episodes) control steps of each episode

    def stable_at(self, streak: int = 10) -> list[int | None]:
        """Per run: the first episode (1-based) of the first `streak` catches in a row."""
        out: list[int | None] = []
        for row in self.caught:
            run, first = 0, None
            for i, ok in enumerate(row):
                run = run + 1 if ok else 0
                if run == streak:
                    first = i - streak + 2
                    break
            out.append(first)
        return out


def run_episodes(
    step,
    episode_start,
    runs: int,
    episodes: int,
    cfg: CupConfig | None = None,  # type: ignore[no-untyped-def]
    seed: int = 7,
) -> CupCurve:
    """Drive `runs` learners, each until it finished `episodes` episodes.
    step(states, rewards, terminal) -> actions is the agent loop (qt_step's
    contract: the reward of the last action, the state it led to; -1 where
    terminal); episode_start(which) is called where an episode was cut by
    the time limit (no terminal update)."""
    cup = Cup(runs, cfg, seed=seed)
    s = cup.state()
    r = np.zeros(runs)
    term = np.zeros(runs, dtype=bool)
    ep = np.zeros(runs, dtype=np.int64)
    ret = np.zeros(runs)
    out_r = np.full((runs, episodes), np.nan)
    out_c = np.zeros((runs, episodes), dtype=bool)
    out_n = np.zeros((runs, episodes), dtype=np.int64)
    idx = np.arange(runs)
    while ep.min() < episodes:
        a = step(s, r, term)
        # a run whose episode just ended restarts: no reward for the jump
        cup.reset(term)
        r, t2, caught, cut = cup.step(np.where(term, 2, a))
        r = np.where(term, 0.0, r)
        t2, caught, cut = t2 & ~term, caught & ~term, cut & ~term
        cup.reset(term)
        ret += r
        end = (t2 | cut) & (ep < episodes)
        out_r[idx[end], ep[end]] = ret[end]
        out_c[idx[end], ep[end]] = caught[end]
        out_n[idx[end], ep[end]] = cup.t[end]
        ep += t2 | cut
        ret[t2 | cut] = 0.0
        if cut.any():
            episode_start(cut)
            cup.reset(cut)
        term = t2
        s = cup.state()
    return CupCurve(out_r, out_c, out_n)
