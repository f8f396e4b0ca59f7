"""The Tony Tank in the light room with Watkins's Q(lambda) and SARSA(lambda)
(the int8 trace core through ctypes, the brick's Q(lambda) program's rule)
beside the one-step rules, on the learning issue's evaluation: 16 seeds,
30,000 steps, a candidate table every 500 steps chosen on the validation
starts, every figure on 200 test starts. The question: does a trace help
the table hold what it learned (the last table's success)?"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from brickrl.core import fixedpoint as fp
from brickrl.core.mirror_trace import REPLACE, SARSA_LAMBDA, WATKINS, TraceParams
from brickrl.core.tracelib import CTraceCore
from brickrl.tasks.app_loop import APP_TOLERANCE
from brickrl.tasks.episodes import train
from brickrl.tasks.registry import TASKS
from brickrl.training import evaluation as ev
from brickrl.training.selection import VALIDATION_STARTS, best_index
from brickrl.training.study import study
from brickrl_sim.lightroom import load_room

SEEDS = list(range(1, 17))
STEPS, EVERY, STARTS = 30_000, 500, 200
CAP = 32  # as the brick's program (tony_trace_app.h)


class TraceBrain:
    """n trace learners (C, one per seed) on the vectorised Tony task."""

    def __init__(self, n: int, params: TraceParams, seeds: list[int]) -> None:
        task = TASKS["tony"]
        self.cores = [CTraceCore(task.n_states, task.n_actions, CAP, replace(params, seed=s)) for s in seeds]
        self.task = task.vec(n, APP_TOLERANCE)

    def decide(self, s, new_episode):  # type: ignore[no-untyped-def]
        self.task.new_episode(new_episode)
        for i in np.flatnonzero(new_episode):
            self.cores[i].episode_start()  # as the mirror: no learning across the jump
        state, reward = self.task.observe(s.left, s.right, s.front, s.rear)
        out = [c.step(int(state[i]), int(reward[i])) for i, c in enumerate(self.cores)]
        a = np.array([o[0] for o in out if o is not None], dtype=np.int64)
        self.task.act(a)
        return a // 3, a % 3


def _trace_runs(params: TraceParams, room) -> tuple[list[float], list[float]]:  # type: ignore[no-untyped-def]
    task = TASKS["tony"]
    n = len(SEEDS)
    brain = TraceBrain(n, params, SEEDS)
    taken, at = [], []

    def snap(tr, _light):  # type: ignore[no-untyped-def]
        at.append(tr.steps // n)
        taken.append(np.array([c.table() for c in brain.cores]))

    train(brain, room, n, STEPS, 1, every=EVERY, on_every=snap)
    tables = np.stack(taken, axis=1)  # (seeds, snapshots, states, actions)
    k = tables.shape[1]
    flat = tables.reshape(n * k, task.n_states, task.n_actions)
    val = ev.greedy_scores(flat, task, room, VALIDATION_STARTS, ev.VALIDATION_SEED)
    test = ev.greedy_scores(flat, task, room, STARTS, ev.TEST_SEED)
    kept, last = [], []
    for i in range(n):
        b = best_index(val[i * k : (i + 1) * k], at)
        kept.append(test[i * k + b].success_rate)
        last.append(test[i * k + k - 1].success_rate)
    return kept, last


def _pct(v: list[float]) -> str:
    a = np.array(v) * 100
    return f"{np.median(a):.0f}% ({np.percentile(a, 10):.0f}-{np.percentile(a, 90):.0f}, min {a.min():.0f})"


def tony_traces() -> tuple[list, list[str]]:
    room = load_room("default")
    rows = []
    for name, algo in (("Q-learning", fp.QLEARN), ("SARSA", fp.SARSA)):
        p = fp.Params(algo, fp.ROUND_STOCHASTIC, 115, 115, 38, 1)
        runs = study(TASKS["tony"], p, room, SEEDS, STEPS, EVERY, world_seed=1, test_starts=STARTS)
        rows.append(
            [
                name,
                "-",
                _pct([r.chosen.success_rate for r in runs]),
                _pct([r.final.success_rate for r in runs]),
            ]
        )
    for name, algo in (("Q(lambda), Watkins", WATKINS), ("SARSA(lambda)", SARSA_LAMBDA)):
        for lam in (64, 115):
            p = TraceParams(algo, fp.ROUND_STOCHASTIC, 115, 115, 38, lam, REPLACE, 0, 1)
            kept, last = _trace_runs(p, room)
            rows.append([name, f"{lam / 128:.2f}", _pct(kept), _pct(last)])
    notes = [
        "Tony Tank, default room, seeds 1-16, room seed 1, 30,000 steps, a candidate every 500 steps, chosen "
        "on 100 validation starts, success on 200 test starts (median over seeds, 10th-90th percentile, "
        "minimum); alpha 115/256, gamma 115/128, epsilon 38/256, stochastic rounding; traces replacing, "
        "a list of 32 (the brick's Q(lambda) program uses gamma 1).",
    ]
    head = ["rule", "lambda", "kept table", "last table"]
    return [
        ("Tony Tank in the light room: does a trace help the table hold what it learned?", head, rows)
    ], notes
