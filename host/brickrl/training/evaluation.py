"""Evaluations that tell the truth about a light-seeker table.

Every figure comes from starts chosen by a seed, and the seeds are kept
apart: VALIDATION_SEED's starts choose tables (brickrl.training.selection), the
TEST_SEED's starts only report. A table is scored frozen (the brick's
greedy mode: no exploring, no learning) or still learning (as the brick
runs it, a fresh copy of the table for every start), beside the baselines:
random, Braitenberg and the tabula-rasa learner (an empty table learning
online). Many tables are scored in one vectorised run on the same starts;
each one's score is exactly the one it gets alone (brickrl_sim.lightroom.tiled).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
import numpy.typing as npt

from brickrl.core import fixedpoint as fp
from brickrl.tasks.brains import (
    BraitenbergBrain,
    GreedyBrain,
    HobbyistBrain,
    MirrorBrain,
    RandomBrain,
    as_tables,
)
from brickrl.tasks.episodes import Brain, episode_limit
from brickrl.tasks.registry import TaskSpec
from brickrl_sim.lightroom import Room
from brickrl_sim.lightroom.tiled import TiledWorld

VALIDATION_SEED = 3000  # starts that choose a table
TEST_SEED = 5000  # starts that only report
NEVER = float("inf")


@dataclass(frozen=True)
class Score:
    success_rate: float
    median_time: float | None  # s to the light, over the starts that found it
    median_all: float | None  # s, over all starts, a miss counting as never (None: under half found it)
    mean_time: float  # s, a miss counting as the time limit: the selection score, lower is better
    starts: int
    seed: int
    lamps: tuple[int, ...] = ()  # starts that reached each lamp of the room, in room.lights order

    def as_dict(self) -> dict[str, float | int | None]:
        d = asdict(self)
        d["lamps"] = list(self.lamps)
        return d

    def line(self) -> str:
        med = "-" if self.median_time is None else f"{self.median_time:.1f} s"
        return f"{self.success_rate:.0%} (median {med})"


def _score(found_at: npt.NDArray[np.int64], room: Room, seed: int, lamp: npt.NDArray[np.int64]) -> Score:
    period, limit = room.robot.period, episode_limit(room)
    ok = found_at > 0
    lamps = tuple(int(np.sum(ok & (lamp == k))) for k in range(len(room.lights)))
    times = np.where(ok, found_at * period, NEVER)
    med_all = float(np.median(times))
    return Score(
        float(ok.mean()),
        float(np.median(found_at[ok]) * period) if ok.any() else None,
        med_all if med_all != NEVER else None,
        float(np.where(ok, found_at, limit).mean() * period),
        int(found_at.size),
        seed,
        lamps,
    )


def run_starts(brain: Brain, room: Room, starts: int, seed: int, copies: int = 1) -> list[Score]:
    """Each copy's `starts` starts (the same for every copy) run once, until
    the light or the time limit; a robot that found it stops there."""
    world = TiledWorld(room, starts, copies, seed)
    n = starts * copies
    done = np.zeros(n, dtype=bool)
    found_at = np.full(n, -1, dtype=np.int64)
    lamp = np.full(n, -1, dtype=np.int64)
    new = np.zeros(n, dtype=bool)
    for t in range(episode_limit(room)):
        s = world.sense()
        a, c = brain.decide(s, new)
        world.step(np.where(done, 2, a), np.where(done, 2, c))
        hit = world.found() & ~done
        found_at[hit] = t + 1
        if hit.any():
            lamp[hit] = world.nearest_lamp()[hit]
        done |= hit
        if done.all():
            break
    return [
        _score(found_at[k * starts : (k + 1) * starts], room, seed, lamp[k * starts : (k + 1) * starts])
        for k in range(copies)
    ]


def greedy_scores(
    tables: npt.ArrayLike | bytes, task: TaskSpec, room: Room, starts: int, seed: int
) -> list[Score]:
    """Frozen tables, as the brick's greedy mode runs them."""
    q = as_tables(tables, task)
    return run_starts(GreedyBrain(q, starts, task), room, starts, seed, len(q))


def learning_scores(
    tables: npt.ArrayLike | bytes, task: TaskSpec, params: fp.Params, room: Room, starts: int, seed: int
) -> list[Score]:
    """Tables that keep learning with `params` while they run, as a brick
    does; every start begins from its own copy of the table, with its own
    learner seed (from params.seed and the start's index, the same for
    every table)."""
    q = as_tables(tables, task)
    seeds = np.tile((params.seed * 100_003 + np.arange(starts) + 1) & 0xFFFFFFFF, len(q))
    brain = MirrorBrain(len(seeds), params, seeds, task, np.repeat(q, starts, axis=0))
    return run_starts(brain, room, starts, seed, len(q))


def rates_at(task: TaskSpec, params: fp.Params, steps: int) -> fp.Params:
    """The rates a table learns with after `steps` steps of training: the
    reflex task's fall on the brick (tony_app.h); the others' stay."""
    return task.rates_after(params, steps)


def tabula_rasa(task: TaskSpec, params: fp.Params, room: Room, starts: int, seed: int) -> Score:
    """An empty table learning online from each start: what a learner gets
    with no training at all."""
    empty = np.zeros((1, task.n_states, task.n_actions), dtype=np.int8)
    return learning_scores(empty, task, params, room, starts, seed)[0]


def baseline_scores(room: Room, starts: int, seed: int, rng_seed: int = 1) -> dict[str, Score]:
    """The controllers a table is held against: Braitenberg's crossed wiring,
    the hand-written seeker a careful hobbyist would write (light seeking and
    a scripted bump-and-turn escape), and random motors."""
    return {
        "Braitenberg": run_starts(BraitenbergBrain(starts), room, starts, seed)[0],
        "hand-written": run_starts(HobbyistBrain(starts), room, starts, seed)[0],
        "random": run_starts(RandomBrain(starts, rng_seed), room, starts, seed)[0],
    }


@dataclass(frozen=True)
class Spread:
    """One figure across seeds."""

    median: float
    p10: float
    p90: float
    low: float
    high: float
    n: int

    @classmethod
    def of(cls, values: Sequence[float]) -> Spread:
        v = np.asarray([x for x in values if x is not None and np.isfinite(x)], dtype=float)
        if v.size == 0:
            return cls(float("nan"), float("nan"), float("nan"), float("nan"), float("nan"), 0)
        p10, med, p90 = np.percentile(v, [10, 50, 90])
        return cls(float(med), float(p10), float(p90), float(v.min()), float(v.max()), int(v.size))

    def pct(self) -> str:
        return f"{self.median:.0%} (10-90%: {self.p10:.0%}-{self.p90:.0%}, min {self.low:.0%})"

    def secs(self) -> str:
        if not self.n:
            return "-"
        return f"{self.median:.1f} s ({self.p10:.1f}-{self.p90:.1f})"
