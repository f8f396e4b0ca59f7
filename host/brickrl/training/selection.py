"""Model selection: which of a run's tables to keep.

A learner's greedy policy swings from snapshot to snapshot (the int8 table
under constant exploration keeps moving), so the table a run ends with is
a lottery. Training therefore keeps candidate tables, scores each one
frozen on the VALIDATION starts and keeps the best: the lowest mean time
to the light, a miss counting as the whole time limit (success first,
then speed); a tie goes to the later table. The test starts never take
part: a choice made on them would report its own luck."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from brickrl.tasks.registry import TaskSpec
from brickrl.training import evaluation as ev
from brickrl_sim.lightroom import Room

VALIDATION_STARTS = 100


@dataclass(frozen=True)
class Choice:
    index: int  # into the candidates
    step: int  # the training step the chosen table was taken at
    validation: ev.Score
    candidates: list[ev.Score]  # every candidate's validation score


def best_index(scores: Sequence[ev.Score], steps: Sequence[int]) -> int:
    return min(range(len(scores)), key=lambda i: (scores[i].mean_time, -steps[i]))


def choose(
    tables: npt.ArrayLike,
    steps: Sequence[int],
    task: TaskSpec,
    room: Room,
    starts: int = VALIDATION_STARTS,
    seed: int = ev.VALIDATION_SEED,
) -> Choice:
    if seed == ev.TEST_SEED:
        raise ValueError(f"start seed {seed} holds the test starts: a table chosen on them would be untested")
    q = np.asarray(tables, dtype=np.int8).reshape(-1, task.n_states, task.n_actions)
    if len(q) != len(steps) or len(q) == 0:
        raise ValueError(f"{len(q)} candidate tables for {len(steps)} steps")
    scores = ev.greedy_scores(q, task, room, starts, seed)
    best = best_index(scores, steps)
    return Choice(best, int(steps[best]), scores[best], scores)


def kept_so_far(
    validation: Sequence[ev.Score], steps: Sequence[int], test: Sequence[ev.Score]
) -> list[ev.Score]:
    """For every candidate k: the test score of the table that selection
    would keep had training stopped there (chosen among candidates 0..k on
    validation). What training delivers against robot time."""
    return [test[best_index(validation[: k + 1], steps[: k + 1])] for k in range(len(test))]
