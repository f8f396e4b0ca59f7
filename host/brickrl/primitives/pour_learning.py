"""Learning to pour: a demonstrated tilt fitted as a DMP, then improved by policy search on the
scale's reading (sim/pouring). theta = [g, w / w_scale]: the goal angle (rad) and the kernel
weights in units where one exploration sigma means the same for every parameter.

The demonstration is a teacher's tilt, generated: a minimum-jerk rise to `peak` over tau
seconds with a hump on the way (the hand lingers near the pouring angle), ending at rest.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from brickrl_sim.pouring import PourConfig, PouringTask, Scale

from .dmp import DMP, DMPConfig, fit, integrate
from .policy_search import SearchConfig, SearchHistory, search

FloatArray = npt.NDArray[np.float64]


def demonstration(tau: float = 3.0, peak: float = 1.1, dt: float = 0.01) -> tuple[FloatArray, FloatArray]:
    t = np.arange(round(tau / dt) + 1) * dt
    s = t / tau
    rise = 10 * s**3 - 15 * s**4 + 6 * s**5
    return t, peak * rise + 0.08 * np.sin(np.pi * s) ** 2


@dataclass(frozen=True)
class PourSetup:
    target: float = 0.2  # kg to pour (of 0.4 kg in the container)
    noise: float = 0.0  # kg, the scale's noise (one standard deviation)
    n_kernels: int = 10
    w_scale: float = 100.0
    duration: float = 4.0  # s the primitive plays before the container is righted
    dt: float = 0.01
    demo_tau: float = 3.0
    demo_peak: float = 1.1

    @property
    def task(self) -> PouringTask:
        return PouringTask(self.target, PourConfig(dt=self.dt, scale=Scale(noise=self.noise)))


@dataclass(frozen=True)
class MethodSetup:
    name: str  # "goal" (fd on g only), "fd", "lr", "rw"
    search: SearchConfig
    sigma: FloatArray = field(default_factory=lambda: np.array([0.02]))  # per parameter, broadcast


# Tuned on seeds 100-115 (the benchmark reports seeds 0-15): see bench/results/pouring.md.
METHODS: dict[str, MethodSetup] = {
    "goal": MethodSetup(
        "goal", SearchConfig("fd", iterations=12, variations=2, rate=0.04, draws="sign"), np.array([0.02])
    ),
    "fd": MethodSetup(
        "fd", SearchConfig("fd", iterations=12, variations=12, rate=0.04, draws="sign"), np.array([0.02])
    ),
    "lr": MethodSetup("lr", SearchConfig("lr", iterations=12, variations=12, rate=0.04), np.array([0.02])),
    "rw": MethodSetup(
        "rw", SearchConfig("rw", iterations=16, variations=12, temperature=8.0, decay=0.85), np.array([0.03])
    ),
}


class PourLearner:
    """The demonstration's DMP and the map from theta to angle trajectories and returns."""

    def __init__(self, setup: PourSetup) -> None:
        self.setup = setup
        self.config = DMPConfig(n_kernels=setup.n_kernels)
        t, y = demonstration(setup.demo_tau, setup.demo_peak, setup.dt)
        self.demo_t, self.demo_y = t, y
        self.dmp: DMP = fit(t, y, self.config)
        self.task = setup.task
        self.clean = PouringTask(setup.target, PourConfig(dt=setup.dt))  # the truth, for reporting
        self.steps = round(setup.duration / setup.dt)

    @property
    def theta0(self) -> FloatArray:
        return np.concatenate([[self.dmp.g], self.dmp.w / self.setup.w_scale])

    def angles(self, theta: FloatArray) -> FloatArray:
        th = np.atleast_2d(theta)
        y, _, _ = integrate(
            self.config,
            self.dmp.y0,
            th[:, 0],
            th[:, 1:] * self.setup.w_scale,
            self.dmp.tau,
            self.setup.dt,
            self.steps,
        )
        return y

    def poured(self, theta: FloatArray) -> FloatArray:
        """True (noise-free) poured mass, kg."""
        return self.clean.rollout(self.angles(theta)).poured


@dataclass(frozen=True)
class PourRun:
    method: str
    seed: int
    noise: float
    history: SearchHistory
    poured: FloatArray  # (iterations,) true mass poured by each reference rollout
    final_poured: float  # by the last theta, one noise-free evaluation outside the budget
    rollouts_to_within: int | None  # rollouts spent when a reference first poured within 1%
    stays_within: bool  # every later reference and the last theta within 1%


def learn(setup: PourSetup, method: MethodSetup, seed: int, learner: PourLearner | None = None) -> PourRun:
    learner = learner or PourLearner(setup)
    rng = np.random.default_rng(seed)
    poured_ref: list[float] = []

    def returns(theta: FloatArray) -> FloatArray:
        res = learner.task.rollout(learner.angles(theta), rng)
        poured_ref.append(float(res.poured[0]))
        return learner.task.returns(res.reading)

    theta0 = learner.theta0
    mask = None
    if method.name == "goal":
        mask = np.zeros_like(theta0)
        mask[0] = 1.0
    hist = search(returns, theta0, method.sigma, method.search, rng, mask)
    poured = np.array(poured_ref)
    final = float(learner.poured(hist.theta[-1])[0])
    ok = learner.task.within(poured)
    first = int(np.argmax(ok)) if ok.any() else None
    spent_before = np.concatenate([[0], hist.rollouts[:-1]])
    reached = int(spent_before[first] + 1) if first is not None else None
    stays = first is not None and bool(ok[first:].all()) and bool(learner.task.within(final))
    return PourRun(method.name, seed, setup.noise, hist, poured, final, reached, stays)
