"""Many seeds of each learner on the pouring task, and their spread."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from .pour_learning import METHODS, PourLearner, PourRun, PourSetup, learn


@dataclass(frozen=True)
class Spread:
    """Rollouts to within 1% over the seeds that got there; `reached` counts them.

    The target is met when every seed reaches 1% and its last parameters still pour within 1%.
    """

    seeds: int
    reached: int
    stays: int  # seeds that stayed within 1% to the end
    ends: int  # seeds whose last parameters pour within 1%
    median: float | None
    p10: float | None
    p90: float | None
    worst: int | None
    final_err_median: float  # |final poured - target| / target, %
    final_err_worst: float

    @staticmethod
    def of(runs: Sequence[PourRun], target: float) -> Spread:
        got = [r.rollouts_to_within for r in runs if r.rollouts_to_within is not None]
        err = np.array([abs(r.final_poured - target) / target * 100 for r in runs])
        q = (lambda p: float(np.percentile(got, p))) if got else (lambda p: None)
        return Spread(
            seeds=len(runs),
            reached=len(got),
            stays=sum(r.stays_within for r in runs),
            ends=int(np.sum(err <= 1.0)),
            median=q(50),
            p10=q(10),
            p90=q(90),
            worst=max(got) if len(got) == len(runs) else None,
            final_err_median=float(np.median(err)),
            final_err_worst=float(err.max()),
        )

    @property
    def met(self) -> bool:
        return self.reached == self.seeds and self.ends == self.seeds

    def text(self) -> str:
        if not self.reached:
            return f"0 of {self.seeds} seeds"
        worst = str(self.worst) if self.worst is not None else "never"
        return f"{self.median:.0f} ({self.p10:.0f}-{self.p90:.0f}, worst {worst})"


@dataclass(frozen=True)
class Study:
    setup: PourSetup
    method: str
    runs: list[PourRun]
    spread: Spread
    rollouts_per_iteration: int


def study(
    setup: PourSetup, methods: Sequence[str], seeds: Sequence[int], noises: Sequence[float]
) -> list[Study]:
    out: list[Study] = []
    for noise in noises:
        s = replace(setup, noise=noise)
        learner = PourLearner(s)
        for name in methods:
            m = METHODS[name]
            runs = [learn(s, m, seed, learner) for seed in seeds]
            out.append(Study(s, name, runs, Spread.of(runs, s.target), m.search.variations + 1))
    return out
