"""Experiment: can a 24-state int8 table that the brick ends with, with no
simulator choosing it, find the light? (issue 26, point 1: the groundwork.)

The Tony Tank's states cannot see a loop, and frozen tables fail by
dithering. This asks, on the vectorised int8 mirror (VecQCore) and one
task written here in Python only (not yet in the firmware):

1. A state space that can: the light relation (3) x a contact memory (8):
   free (mean light under or over LEVEL), front touch, rear touch, and
   the steps after a front bump split in two phases (backing: the first
   ESCAPE - TURN steps, turning: the last TURN), two codes unused. Is a
   table of this shape good enough? The hand-written controller written as
   such a table (the upper bound a learner could reach) on every shipped
   room.
2. Learners in it on 16 seeds, 12,000 steps (20 robot-minutes): the final
   table, frozen, on the 200 test starts, for rewards (light change x
   scale, a cost per step and per touch, a bonus on reaching the light as
   a terminal update), discounts, SARSA or Q-learning, and epsilon and
   alpha decaying linearly to an end value.
3. Where the learned tables fail: their escape rows or their seeking rows
   (each swapped for the hand-written table's).
4. Eligibility traces (float SARSA(lambda), a prototype): does lambda 0.9
   fix credit assignment over the escape?

Writes experiments/results/light_settle.md:

    .venv/bin/python -m experiments.light_settle      # about 5 minutes
"""

from __future__ import annotations

import platform
import time
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from brickrl.core import fixedpoint as fp
from brickrl.core.mirror_vec import VecQCore
from brickrl.tasks.episodes import Tracker, episode_limit
from brickrl.tasks.registry import TaskSpec
from brickrl.training import evaluation as ev
from brickrl_sim.lightroom import Room, World, load_room

Ints = npt.NDArray[np.int64]
Cfg = dict[str, Any]
TOL = 3
STATES, ACTIONS = 24, 9
SEEDS = list(range(1, 17))
STEPS = 12_000
ROOMS = ("default", "wall", "dim", "large", "corner", "small")
# actions: mode_a * 3 + mode_c; A the left wheel; modes 0 forward, 1 back, 2 stop
FF, FB, BF, BB, SF, FS = 0, 1, 3, 4, 6, 2
SUBS = ("free, dim", "free, bright", "front", "rear", "backing", "turning")


class EscapeTask:
    """relation * 8 + contact memory; reward as the configuration says."""

    def __init__(self, n: int, cfg: Cfg) -> None:
        self.cfg, self.n = cfg, n
        self.last_light = np.zeros(n, np.int64)
        self.have_last = np.zeros(n, bool)
        self.esc = np.zeros(n, np.int64)
        self.best = np.zeros(n, np.int64)  # the stall codes' memory (cfg "stall")
        self.stall = np.zeros(n, np.int64)

    def new_episode(self, which: npt.NDArray[np.bool_]) -> None:
        self.last_light[which] = 0
        self.have_last[which] = False
        self.esc[which] = 0
        self.best[which] = 0
        self.stall[which] = 0

    def observe(self, left: Ints, right: Ints, front: Ints, rear: Ints) -> tuple[Ints, Ints]:
        c = self.cfg
        light = (left + right) >> 1
        touch = (front != 0) | (rear != 0)
        r = np.where(self.have_last, (light - self.last_light) * c.get("scale", 2), 0)
        r = r - c.get("step", 1) - np.where(touch, c.get("touch", 4), 0)
        self.last_light, self.have_last[:] = light, True
        d = left - right
        rel = np.where(d > TOL, 0, np.where(-d > TOL, 1, 2))
        esc, turn = c.get("escape", 9), c.get("turn", 6)
        self.esc = np.where(front != 0, esc, np.maximum(self.esc - 1, 0))
        lvl = (light >= c.get("level", 30)).astype(np.int64)
        sub = np.where(
            front != 0,
            2,
            np.where(rear != 0, 3, np.where(self.esc > turn, 4, np.where(self.esc > 0, 5, lvl))),
        )
        if c.get("stall"):  # the unused codes 6, 7: free, and the light has not risen for that many steps
            up = light > self.best
            self.best, self.stall = np.where(up, light, self.best), np.where(up, 0, self.stall + 1)
            sub = np.where((self.stall > c["stall"]) & (sub < 2), sub + 6, sub)
            old = self.stall > 2 * c["stall"]  # a stall is forgotten after as long again
            self.best, self.stall = np.where(old, light, self.best), np.where(old, 0, self.stall)
        return rel * 8 + sub, np.clip(r, -128, 127)

    def act(self, a: Ints) -> None:
        pass


def spec(cfg: Cfg) -> TaskSpec:
    return TaskSpec("escape", 99, STATES, ACTIONS, lambda n, _tol: EscapeTask(n, cfg), str, "")


def hand_table(spin: int = BF) -> npt.NDArray[np.int8]:
    """The hand-written controller in these states: seek on one wheel, back
    off a bump, then turn on the spot; a rear bump drives on."""
    q = np.zeros((STATES, ACTIONS), np.int8)
    for rel, seek in enumerate((SF, FS, FF)):
        for sub, a in enumerate((seek, seek, BB, FF, BB, spin, FF, FF)):
            q[rel * 8 + sub, a] = 10
    return q


def train(
    cfg: Cfg,
    room: Room,
    seeds: list[int],
    steps: int = STEPS,
    every: int = 0,
    world_seed: int = 1,
    finds: list[Ints] | None = None,
) -> npt.NDArray[np.int8]:
    """Final tables (seeds, 24, 9), or with `every` the tables dumped every
    that many steps (seeds, dumps, 24, 9); the schedules move linearly from
    the start value to the end value over the run. `finds` receives how
    often each learner reached the light."""
    n = len(seeds)
    e0, a0 = cfg.get("eps", 38), cfg.get("alpha", 115)
    e1, a1 = cfg.get("eps_end", e0), cfg.get("alpha_end", a0)
    core = VecQCore(
        n,
        STATES,
        ACTIONS,
        cfg.get("algo", fp.SARSA),
        fp.ROUND_STOCHASTIC,
        a0,
        cfg.get("gamma", 128),
        e0,
        seeds,
    )
    task, world, tr = EscapeTask(n, cfg), World(room, n, world_seed), Tracker(n, episode_limit(room))
    new = np.zeros(n, bool)
    goal = cfg.get("goal", 0)
    dumps = []
    found = np.zeros(n, np.int64)
    for t in range(steps):
        f = t / steps
        core.epsilon[:] = round(e0 + (e1 - e0) * f)
        core.alpha[:] = round(a0 + (a1 - a0) * f)
        s = world.sense()
        task.new_episode(new)
        core.have_prev[new] = False
        st, r = task.observe(s.left, s.right, s.front, s.rear)
        a, _ = core.step(st, r)
        world.step(a // 3, a % 3)
        found += world.found()
        if goal:  # the step that reached the light ends the episode: a terminal update
            m = world.found() & core.have_prev
            core.update(core.prev_s, core.prev_a, np.full(n, goal), core.prev_s, np.zeros(n, np.int64), m, m)
        new = tr.after_step(world)
        if every and (t + 1) % every == 0:
            dumps.append(core.q.copy())
    if finds is not None:
        finds.append(found)
    return np.stack(dumps, 1) if every else core.q.copy()


def train_lambda(cfg: Cfg, room: Room, n: int = 16, steps: int = STEPS) -> npt.NDArray[np.int8]:
    """Float SARSA(lambda), replacing traces, the same task and schedules
    (a prototype: the firmware's SARSA(lambda) is qtrace.c)."""
    rng = np.random.default_rng(1)
    q, e, idx = np.zeros((n, STATES, ACTIONS)), np.zeros((n, STATES, ACTIONS)), np.arange(n)
    task, world, tr = EscapeTask(n, cfg), World(room, n, 1), Tracker(n, episode_limit(room))
    new, have = np.zeros(n, bool), np.zeros(n, bool)
    ps, pa = np.zeros(n, np.int64), np.zeros(n, np.int64)
    lam, goal = cfg["lam"], cfg.get("goal", 120)
    for t in range(steps):
        f = t / steps
        eps = cfg.get("eps", 0.15) * (1 - f) + cfg.get("eps_end", 0.0) * f
        al = cfg.get("alpha", 0.45) * (1 - f) + cfg.get("alpha_end", 0.08) * f
        s = world.sense()
        task.new_episode(new)
        have[new], e[new] = False, 0
        st, r = task.observe(s.left, s.right, s.front, s.rear)
        row = q[idx, st]
        greedy = np.argmax(row + 1e-6 * rng.random(row.shape), 1)
        a = np.where(rng.random(n) < eps, rng.integers(0, ACTIONS, n), greedy)
        d = r + q[idx, st, a] - q[idx, ps, pa]
        e[idx[have], ps[have], pa[have]] = 1.0
        q += al * (d * have)[:, None, None] * e
        e *= lam
        world.step(a // 3, a % 3)
        ps, pa, have[:] = st, a, True
        found = world.found()
        e[idx, ps, pa] = 1.0
        q += al * ((goal - q[idx, ps, pa]) * found)[:, None, None] * e
        new = tr.after_step(world)
        e[new] = 0
    return np.clip(np.round(q), -128, 127).astype(np.int8)


def frozen(tables: npt.NDArray[np.int8], cfg: Cfg, room: Room) -> npt.NDArray[np.float64]:
    return np.array([s.success_rate for s in ev.greedy_scores(tables, spec(cfg), room, 200, ev.TEST_SEED)])


def _spread(v: npt.NDArray[np.float64]) -> list[str]:
    med, low = f"{np.median(v):.0%}", f"{v.min():.0%}"
    return [med, low, f"{(v >= 0.95).sum()} of {len(v)}", f"{(v >= 0.8).sum()}"]


DECAY: Cfg = {"eps_end": 0, "alpha_end": 20}  # epsilon 38/256 -> 0, alpha 115/256 -> 20/256
WIDE: Cfg = {"eps_end": 0, "alpha_end": 10}
PAPERISH: Cfg = {"gamma": 115, "scale": 4, "step": 2}
LEARNERS: list[tuple[str, Cfg]] = [
    ("SARSA, gamma 0.9, light x4, step -2, no bonus, constant", PAPERISH),
    ("+ reaching bonus 120", {**PAPERISH, "goal": 120}),
    ("+ epsilon to 0, alpha to 20/256", {**PAPERISH, "goal": 120, **DECAY}),
    ("gamma 1, light x2, step -1, bonus, decaying", {"scale": 2, "goal": 120, **DECAY}),
    ("gamma 1, no light term, step -1, bonus, decaying", {"scale": 0, "goal": 120, **DECAY}),
    ("gamma 0.98, no light term, bonus, decaying", {"gamma": 125, "scale": 0, "goal": 120, **DECAY}),
    ("Q-learning, gamma 1, light x2, bonus, decaying", {"algo": fp.QLEARN, "scale": 2, "goal": 120, **DECAY}),
    ("gamma 1, light x2, bonus, epsilon 60 to 0, alpha to 10", {"scale": 2, "goal": 120, "eps": 60, **WIDE}),
]  # fmt: skip


def main() -> None:
    t0 = time.time()
    out = ["# Can the table the brick ends with find the light? (24 states, no selection)", ""]
    out += [f"Made by `python -m experiments.light_settle` on {time.strftime('%Y-%m-%d')}, "
            f"{platform.machine()}, Python {platform.python_version()}.", ""]  # fmt: skip
    best: Cfg = {"scale": 2, "goal": 120, "eps_end": 0, "alpha_end": 20}
    out += ["## 1. The hand-written controller as a table of these states (what a learner could reach)", ""]
    out += ["| room | hand table, frozen | spin left (BF) | spin right (FB) | hand-written controller |"]
    out += ["|---|---|---|---|---|"]
    from brickrl.tasks.brains import HobbyistBrain

    for name in ROOMS:
        room = load_room(name)
        lf, rt = (frozen(hand_table(s)[None], best, room)[0] for s in (BF, FB))
        hb = ev.run_starts(HobbyistBrain(200), room, 200, ev.TEST_SEED)[0].success_rate
        out.append(f"| {name} | {max(lf, rt):.0%} | {lf:.0%} | {rt:.0%} | {hb:.0%} |")
    out += ["", "## 2. Learners in these states: the final table, frozen, 16 seeds, 12,000 steps", ""]
    out += ["| learner | room | median | min | seeds at 95% | at 80% |", "|---|---|---|---|---|---|"]
    for label, cfg in LEARNERS:
        for name in ("default", "wall"):
            room = load_room(name)
            cells = _spread(frozen(train(cfg, room, SEEDS), cfg, room))
            out.append(f"| {label} | {name} | " + " | ".join(cells) + " |")
            print(out[-1], flush=True)
    out += ["", "## 3. Which rows fail (default room, the row 'gamma 1, light x2, ...' above)", ""]
    room = load_room("default")
    fin = train(best, room, SEEDS)
    hand = hand_table()
    seek = [r * 8 + k for r in range(3) for k in (0, 1)]
    escape = [r * 8 + k for r in range(3) for k in (2, 3, 4, 5)]
    a, b = fin.copy(), fin.copy()
    a[:, escape] = hand[escape]
    b[:, seek] = hand[seek]
    out += ["| table | median | min | seeds at 95% | at 80% |", "|---|---|---|---|---|"]
    rows = (("learned", fin), ("learned seeking, hand escape", a), ("hand seeking, learned escape", b))
    for label, t in rows:
        out.append(f"| {label} | " + " | ".join(_spread(frozen(t, best, room))) + " |")
    out += ["", "## 4. Does the run pass through a good table? (default room, the same learner)", ""]
    dumps = train(best, room, SEEDS, every=500)
    k = dumps.shape[1]
    every = frozen(dumps.reshape(-1, STATES, ACTIONS), best, room).reshape(len(SEEDS), k)
    out += ["| table | median | min | seeds at 95% | at 80% |", "|---|---|---|---|---|"]
    out.append("| final | " + " | ".join(_spread(every[:, -1])) + " |")
    out.append(
        f"| best of the {k} dumps, chosen on the test starts themselves (an upper bound, not a result) | "
        + " | ".join(_spread(every.max(axis=1)))
        + " |"
    )
    out.append(f"| every dump, pooled | {np.median(every):.0%} | {every.min():.0%} | - | - |")
    top2 = np.sort(fin.astype(np.int64), axis=2)[:, :, -2:]
    gap = (top2[:, :, 1] - top2[:, :, 0])[:, [r * 8 + k for r in range(3) for k in range(6)]]
    out += [
        "",
        f"Action gaps of the final tables (best minus second best, the 18 used states of 16 seeds): "
        f"median {np.median(gap):.0f}, {np.mean(gap <= 1):.0%} at most 1 unit, largest {gap.max()}; "
        f"values span {int(fin.min())} .. {int(fin.max())}.",
    ]
    out += ["", "## 5. Float SARSA(lambda), replacing traces (default room, gamma 1, light x2, bonus)", ""]
    out += ["| lambda | median | min | seeds at 95% | at 80% |", "|---|---|---|---|---|"]
    for lam in (0.0, 0.9):
        cfg = {"scale": 2, "goal": 120, "lam": lam}  # float rates: epsilon 0.15 -> 0, alpha 0.45 -> 0.08
        out.append(f"| {lam} | " + " | ".join(_spread(frozen(train_lambda(cfg, room), cfg, room))) + " |")
    out += ["", f"{time.time() - t0:.0f} s.", ""]
    path = Path(__file__).parent / "results" / "light_settle.md"
    path.write_text("\n".join(out))
    print("\n".join(out))


if __name__ == "__main__":
    main()
