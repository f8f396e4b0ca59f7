"""Experiment: why the final table of light_settle's best learner does not
settle (issue 26, point 1; the sequel to light_settle.py, its states,
task and learner, on the vectorised int8 mirror).

Four questions, 16 learner seeds each, the final table frozen on the 200
test starts:

1. What does a run see? How often each learner reaches the light in its
   20 robot-minutes (the only times the reaching bonus is paid), in the
   default room and behind the wall.
2. Is it time? The same learner for 4 x as long (80 robot-minutes), its
   step size ending at 20/256 or 4/256.
3. How much is the figure itself noise? The same learner on another draw
   of training starts (the world's seed), nothing else changed.
4. Does a state that sees a stall help? The two unused contact codes
   mark "free, and the mean light has not risen for 2 s" (the loops of
   issue 26 net no light), on both draws of starts.
5. Do the int8 traces help (qtrace.c: SARSA(lambda), Watkins's Q(lambda),
   replacing traces, the schedules changed between episodes)?
6. Does the greedy tie-break matter? The lowest index (the brick's
   qc_greedy: a tie of untouched zeros drives forward) against a random
   choice among the best, or among those within one unit of it.

Writes experiments/results/light_budget.md:

    .venv/bin/python -m experiments.light_budget      # about 3 minutes
"""

from __future__ import annotations

import platform
import time
from pathlib import Path

import numpy as np
import numpy.typing as npt

from brickrl.core import fixedpoint as fp
from brickrl.core.mirror_trace import REPLACE, SARSA_LAMBDA, WATKINS, TraceParams
from brickrl.core.tracelib import CTraceCore
from brickrl.tasks.brains import GreedyBrain
from brickrl.tasks.episodes import Sense, Tracker, episode_limit
from brickrl.training import evaluation as ev
from brickrl_sim.lightroom import Room, World, load_room

from .light_settle import SEEDS, STEPS, Cfg, EscapeTask, Ints, _spread, frozen, spec, train

BEST: Cfg = {"scale": 2, "goal": 120, "eps_end": 0, "alpha_end": 20}  # light_settle's best row
WHAT = [
    "- A run pays its reaching bonus some 16 times in 20 robot-minutes in the default room and almost",
    "  never behind the wall: what the table learns there comes from the light-change and step terms alone.",
    "- Time is not what is missing: 4 x as long ends no better (the final table is as unsettled at the end",
    "  of a long run as of a short one).",
    "- The figures move by 15-20 points of median with the draw of training starts alone; a change smaller",
    "  than that (the stall codes, schedules) cannot be told from noise on 16 seeds. Compare on two draws.",
    "- Traces do not help here: int8 SARSA(lambda) and Watkins's Q(lambda) end no better than SARSA.",
    "- The lowest-index tie-break is worth 20 points: untouched ties drive forward, which is a good default;",
    "  a random tie-break (what exploration does) does not save a frozen table.",
    "- Not found here: a learner whose final table settles. What is left to try: values that separate",
    "  actions by more than the estimate's noise (a return per episode, not per step: Monte Carlo or",
    "  lambda near 1 in int8, qtrace.c), a reaching signal from the light sensors the brick can compute,",
    "  and exploration that reaches the lamp behind the wall in training at all.",
]
HEAD = "| learner | median | min | seeds at 95% | at 80% |\n|---|---|---|---|---|"


class TieBrain(GreedyBrain):
    """Greedy on a frozen table, a tie (or anything within `within` units of
    the best) broken by a seeded draw."""

    def __init__(self, tables: npt.NDArray[np.int8], starts: int, cfg: Cfg, within: int) -> None:
        super().__init__(tables, starts, spec(cfg))
        self.within, self.rng = within, np.random.default_rng(5)

    def decide(self, s: Sense, new_episode: npt.NDArray[np.bool_]) -> tuple[Ints, Ints]:
        self.task.new_episode(new_episode)
        state, _ = self.task.observe(s.left, s.right, s.front, s.rear)
        row = self.q[self._idx, state].astype(np.int64)
        top = row >= row.max(axis=1, keepdims=True) - self.within
        a = np.argmax(self.rng.random(row.shape) * top, axis=1).astype(np.int64)
        self.task.act(a)
        return a // 3, a % 3


def _trace_params(cfg: Cfg, seed: int, eps: int, alpha: int) -> TraceParams:
    mixed = (seed * 7919 + eps * 104729 + alpha * 31 + 1) & 0xFFFFFFFF  # set_params restarts the PRNG
    algo, lam = cfg.get("algo", SARSA_LAMBDA), cfg.get("lam", 115)
    return TraceParams(algo, fp.ROUND_STOCHASTIC, alpha, 128, eps, lam, REPLACE, 0, mixed)


def train_traces(cfg: Cfg, room: Room, seeds: list[int]) -> npt.NDArray[np.int8]:
    """BEST's task and schedules on the C trace core, one per seed; the
    parameters change only between episodes (qt_set_params clears the traces)."""
    n, e0, a0, e1, a1 = len(seeds), 38, 115, 0, 20
    cores = [CTraceCore(24, 9, 32, _trace_params(cfg, s, e0, a0)) for s in seeds]
    now = [(e0, a0)] * n
    task, world, tr = EscapeTask(n, cfg), World(room, n, 1), Tracker(n, episode_limit(room))
    new = np.ones(n, bool)
    for t in range(STEPS):
        want = (round(e0 + (e1 - e0) * t / STEPS), round(a0 + (a1 - a0) * t / STEPS))
        s = world.sense()
        task.new_episode(new)
        for i in np.flatnonzero(new):
            if now[i] != want:
                now[i] = want
                cores[i].set_params(_trace_params(cfg, seeds[i], *want))
            cores[i].episode_start()
        st, r = task.observe(s.left, s.right, s.front, s.rear)
        a = np.array([cores[i].step(int(st[i]), int(r[i]))[0] for i in range(n)])  # type: ignore[index]
        world.step(a // 3, a % 3)
        for i in np.flatnonzero(world.found()):  # the reaching bonus, a terminal update
            cores[i].step(int(st[i]), cfg["goal"], True)
        new = tr.after_step(world)
    return np.array([c.table() for c in cores])


def _row(label: str, v: npt.NDArray[np.float64]) -> str:
    return f"| {label} | " + " | ".join(_spread(v)) + " |"


def main() -> None:
    t0 = time.time()
    out = ["# Why the final table does not settle (24 states, no selection)", ""]
    out += [f"Made by `python -m experiments.light_budget` on {time.strftime('%Y-%m-%d')}, "
            f"{platform.machine()}, Python {platform.python_version()}. The learner: light_settle's best "
            "(SARSA, gamma 1, light change x2, -1 a step, 120 on reaching the light, epsilon 38/256 and "
            "alpha 115/256 falling linearly to 0 and 20/256), 16 seeds.", ""]  # fmt: skip
    room = load_room("default")
    out += ["## 1. How often a run reaches the light (12,000 steps, 20 robot-minutes)", ""]
    out += ["| room | finds per learner: median | min | max | final table, frozen: median | min |"]
    out += ["|---|---|---|---|---|---|"]
    finals: dict[str, npt.NDArray[np.int8]] = {}
    for name in ("default", "wall"):
        finds: list[Ints] = []
        r = load_room(name)
        finals[name] = train(BEST, r, SEEDS, finds=finds)
        f, v = finds[0], frozen(finals[name], BEST, r)
        cells = [f"{np.median(f):.0f}", str(f.min()), str(f.max()), f"{np.median(v):.0%}", f"{v.min():.0%}"]
        out.append(f"| {name} | " + " | ".join(cells) + " |")
        print(out[-1], flush=True)
    out += ["", "## 2. Four times as long (48,000 steps, 80 robot-minutes), default room", "", HEAD]
    out.append(_row("20 robot-minutes", frozen(finals["default"], BEST, room)))
    slow: Cfg = {**BEST, "alpha_end": 4}
    longer: list[tuple[str, Cfg]] = [("80 robot-minutes", BEST), ("80 robot-minutes, alpha to 4/256", slow)]
    for label, cfg in longer:
        out.append(_row(label, frozen(train(cfg, room, SEEDS, 4 * STEPS), cfg, room)))
        print(out[-1], flush=True)
    out += ["", "## 3-4. Another draw of training starts; a state that sees a stall (default room)", "", HEAD]
    stall: Cfg = {**BEST, "stall": 20}
    for label, cfg in (("as above", BEST), ("stall codes after 2 s", stall)):
        for ws in (1, 2):
            v = frozen(train(cfg, room, SEEDS, world_seed=ws), cfg, room)
            out.append(_row(f"{label}, starts drawn with seed {ws}", v))
            print(out[-1], flush=True)
    out += ["", "## 5. The int8 trace core in these states (default room, BEST's task, schedules)", "", HEAD]
    traces: list[tuple[str, Cfg]] = [
        ("SARSA(lambda), lambda 115/128", BEST),
        ("SARSA(lambda), lambda 64/128", {**BEST, "lam": 64}),
        ("Watkins's Q(lambda), lambda 115/128", {**BEST, "algo": WATKINS}),
    ]
    for label, cfg in traces:
        out.append(_row(label, frozen(train_traces(cfg, room, SEEDS), cfg, room)))
        print(out[-1], flush=True)
    out += ["", "## 6. The greedy tie-break (the 16 final tables of section 1, default room)", "", HEAD]
    q = finals["default"]
    out.append(_row("lowest index (qc_greedy)", frozen(q, BEST, room)))
    for within, label in ((0, "random among the best"), (1, "random within 1 unit of the best")):
        scores = ev.run_starts(TieBrain(q, 200, BEST, within), room, 200, ev.TEST_SEED, len(q))
        out.append(_row(label, np.array([s.success_rate for s in scores])))
    out += ["", "## What it says", "", *WHAT, "", f"{time.time() - t0:.0f} s.", ""]
    (Path(__file__).parent / "results" / "light_budget.md").write_text("\n".join(out))
    print("\n".join(out))


if __name__ == "__main__":
    main()
