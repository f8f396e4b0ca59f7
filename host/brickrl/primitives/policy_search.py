"""Episodic policy search on a parameter vector theta, from returns J of whole rollouts.

Three updates, each from one batch of rollouts per iteration: the reference theta_h itself
(its return J_ref; it is also the learner's progress) and K variations theta_h + d_k.

- finite differences, as in the lecture (Peters and Schaal 2008, sec. 3.1): random variations
  d_k of +-sigma_i at random (or N(0, diag(sigma^2))), by default in antithetic pairs +d, -d;
  dJ_k = J(theta_h + d_k) - J_ref, the gradient by regression g = (D^T D)^-1 D^T dJ, then
  theta_{h+1} = theta_h + alpha g.
- likelihood ratio (episodic REINFORCE with a Gaussian search distribution around theta_h):
  g = mean_k (J_k - b) d_k / sigma^2, baseline b = J_ref; theta_{h+1} = theta_h + alpha g.
- reward-weighted averaging (as PoWER and PI^2 do): theta_{h+1} = theta_h + sum_k q_k d_k / sum q_k,
  q_k = exp(h (J_k - max J) / (max J - min J)); no learning rate, only the temperature h.

A return function takes parameters (K, n) and gives returns (K,); it may be noisy. Every random
draw is from the generator passed in.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
ReturnFn = Callable[[FloatArray], FloatArray]
METHODS = ("fd", "lr", "rw")


def fd_gradient(d: FloatArray, dj: FloatArray) -> FloatArray:
    """(D^T D)^-1 D^T dJ, by least squares (D may have fewer rows than columns: minimum norm)."""
    g, *_ = np.linalg.lstsq(np.asarray(d, dtype=np.float64), np.asarray(dj, dtype=np.float64), rcond=None)
    return g


def likelihood_ratio_gradient(d: FloatArray, j: FloatArray, sigma: FloatArray, baseline: float) -> FloatArray:
    """The score-function estimate: grad log N(theta + d; theta, sigma^2) = d / sigma^2."""
    d = np.asarray(d, dtype=np.float64)
    return ((np.asarray(j) - baseline)[:, None] * d).mean(axis=0) / np.asarray(sigma) ** 2


def reward_weighted_step(d: FloatArray, j: FloatArray, temperature: float = 10.0) -> FloatArray:
    j = np.asarray(j, dtype=np.float64)
    span = float(j.max() - j.min())
    if span <= 0.0:
        return np.zeros(np.asarray(d).shape[1])
    q = np.exp(temperature * (j - j.max()) / span)
    return (q[:, None] * np.asarray(d)).sum(axis=0) / q.sum()


@dataclass(frozen=True)
class SearchConfig:
    method: str = "fd"
    iterations: int = 20
    variations: int = 8  # K per iteration; each iteration costs K + 1 rollouts
    rate: float = 0.05  # alpha, for fd and lr
    temperature: float = 10.0  # for rw
    decay: float = 1.0  # sigma multiplied by this after each iteration
    # Variations in pairs +d, -d: the curvature's share of dJ cancels in the regression, which
    # otherwise biases the gradient by about J'' sigma, largest near the optimum.
    antithetic: bool = True
    # "sign": each parameter varied by +-sigma at random; "normal": N(0, sigma^2). A normal draw
    # can be near zero, and a regression on dJ / d then divides measurement noise by it: fd uses
    # signs. lr needs normal draws (its score d / sigma^2 is that of the Gaussian).
    draws: str = "normal"

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"method {self.method!r} is not one of {', '.join(METHODS)}")
        if self.draws not in ("normal", "sign"):
            raise ValueError(f"draws {self.draws!r} is not normal or sign")
        if self.method == "lr" and self.draws != "normal":
            raise ValueError("the likelihood-ratio gradient needs normal draws")
        if self.antithetic and self.variations % 2:
            raise ValueError("antithetic variations come in pairs: make variations even")


@dataclass(frozen=True)
class SearchHistory:
    theta: FloatArray  # (iterations + 1, n): theta_0 .. theta_I
    j_ref: FloatArray  # (iterations,): J of theta_h as measured in iteration h
    rollouts: npt.NDArray[np.int64]  # (iterations,): rollouts spent up to and including iteration h


def search(
    returns: ReturnFn,
    theta0: FloatArray,
    sigma: FloatArray,
    config: SearchConfig,
    rng: np.random.Generator,
    mask: FloatArray | None = None,
) -> SearchHistory:
    """Improve theta0 for config.iterations; `mask` (0/1 per parameter) holds the zeros fixed."""
    theta = np.asarray(theta0, dtype=np.float64).copy()
    sig = np.broadcast_to(np.asarray(sigma, dtype=np.float64), theta.shape).copy()
    free = np.ones_like(theta, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
    thetas, j_ref, spent = [theta.copy()], [], []
    used = 0
    for _ in range(config.iterations):
        d = np.zeros((config.variations, theta.size))
        n_draw = config.variations // 2 if config.antithetic else config.variations
        shape = (n_draw, int(free.sum()))
        unit = (
            rng.normal(0.0, 1.0, size=shape) if config.draws == "normal" else rng.choice([-1.0, 1.0], shape)
        )
        draw = unit * sig[free]
        d[:, free] = np.vstack([draw, -draw]) if config.antithetic else draw
        j = np.asarray(returns(np.vstack([theta, theta + d])), dtype=np.float64)
        used += config.variations + 1
        jr, jv = float(j[0]), j[1:]
        step = np.zeros_like(theta)
        if config.method == "fd":
            step[free] = config.rate * fd_gradient(d[:, free], jv - jr)
        elif config.method == "lr":
            step[free] = config.rate * likelihood_ratio_gradient(d[:, free], jv, sig[free], jr)
        else:
            step[free] = reward_weighted_step(d[:, free], jv, config.temperature)
        theta = theta + step
        sig *= config.decay
        thetas.append(theta.copy())
        j_ref.append(jr)
        spent.append(used)
    return SearchHistory(np.array(thetas), np.array(j_ref), np.array(spent, dtype=np.int64))
