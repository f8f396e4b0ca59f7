"""Many seeds at once: train N learners side by side (the vectorised mirror
or the C apps in-process), keep a snapshot every `every` steps, choose
each seed's table on the validation starts and score every snapshot on
the test starts. What the learning curve's band, `brickrl train`'s
summary and the benchmark report across seeds."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from brickrl.core import fixedpoint as fp
from brickrl.tasks.brains import CBrain, MirrorBrain
from brickrl.tasks.episodes import Tracker, train
from brickrl.tasks.registry import TaskSpec
from brickrl.training import evaluation as ev
from brickrl.training.selection import VALIDATION_STARTS, Choice, best_index
from brickrl_sim.lightroom import Room


@dataclass(frozen=True)
class SeedRun:
    seed: int
    steps: list[int]  # the snapshots' training steps
    tables: npt.NDArray[np.int8]  # (snapshots, states, actions)
    choice: Choice | None  # None: trained without model selection
    curve: list[ev.Score]  # every snapshot, frozen, on the test starts

    @property
    def chosen(self) -> ev.Score:
        if self.choice is None:
            raise ValueError(f"seed {self.seed} was trained without model selection")
        return self.curve[self.choice.index]

    @property
    def final(self) -> ev.Score:
        return self.curve[-1]


def snapshots(
    task: TaskSpec,
    params: fp.Params,
    room: Room,
    seeds: Sequence[int],
    steps: int,
    every: int,
    world_seed: int,
    backend: str = "mirror",
) -> tuple[list[int], npt.NDArray[np.int8]]:
    """(steps, tables (seeds, snapshots, states, actions)) of N learners
    trained in one room of N robots."""
    n = len(seeds)
    kind = CBrain if backend == "in-process" else MirrorBrain
    brain = kind(n, params, np.asarray(seeds), task)
    taken: list[npt.NDArray[np.int8]] = []
    at: list[int] = []

    def snap(tr: Tracker, _light: float) -> None:
        at.append(tr.steps // n)
        taken.append(np.array([np.frombuffer(brain.table(i), dtype=np.int8) for i in range(n)]))

    train(brain, room, n, steps, world_seed, every=every, on_every=snap)
    tables = np.stack(taken, axis=1).reshape(n, len(at), task.n_states, task.n_actions)
    return at, tables


def study(
    task: TaskSpec,
    params: fp.Params,
    room: Room,
    seeds: Sequence[int],
    steps: int,
    every: int,
    world_seed: int = 1,
    test_starts: int = 200,
    val_starts: int = VALIDATION_STARTS,
    backend: str = "mirror",
    select: bool = True,
) -> list[SeedRun]:
    """select: also choose each seed's table on the validation starts (the
    costly part: every snapshot of every seed run on them)."""
    at, tables = snapshots(task, params, room, seeds, steps, every, world_seed, backend)
    n, k = tables.shape[:2]
    flat = tables.reshape(n * k, task.n_states, task.n_actions)
    val = ev.greedy_scores(flat, task, room, val_starts, ev.VALIDATION_SEED) if select else None
    test = ev.greedy_scores(flat, task, room, test_starts, ev.TEST_SEED)
    runs = []
    for i, seed in enumerate(seeds):
        choice = None
        if val is not None:
            mine = val[i * k : (i + 1) * k]
            best = best_index(mine, at)
            choice = Choice(best, at[best], mine[best], mine)
        runs.append(SeedRun(int(seed), at, tables[i], choice, test[i * k : (i + 1) * k]))
    return runs
