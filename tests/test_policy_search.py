"""Policy search: each gradient estimate points the right way on a quadratic; goal learning."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from brickrl.primitives.policy_search import (
    SearchConfig,
    fd_gradient,
    likelihood_ratio_gradient,
    reward_weighted_step,
    search,
)
from brickrl.primitives.pour_learning import METHODS, PourLearner, PourSetup, learn


class Quadratic:
    """J(theta) = -(theta - opt)^T A (theta - opt), A positive definite, plus optional noise."""

    def __init__(self, seed: int, n: int, noise: float = 0.0) -> None:
        rng = np.random.default_rng(seed)
        m = rng.normal(size=(n, n))
        self.a = m @ m.T / n + np.eye(n)
        self.opt = rng.normal(size=n)
        self.noise = noise
        self.rng = np.random.default_rng(seed + 1)

    def __call__(self, theta: np.ndarray) -> np.ndarray:
        e = np.atleast_2d(theta) - self.opt
        j = -np.einsum("ki,ij,kj->k", e, self.a, e)
        return j + self.noise * self.rng.normal(size=j.shape)

    def grad(self, theta: np.ndarray) -> np.ndarray:
        return -2.0 * self.a @ (theta - self.opt)


def cosine(a: np.ndarray, b: np.ndarray) -> float:
    return float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31), st.integers(1, 8))
def test_fd_gradient_exact_on_a_quadratic(seed: int, n: int) -> None:
    """Antithetic pairs that span the space: the curvature cancels, the regression is exact."""
    q = Quadratic(seed, n)
    rng = np.random.default_rng(seed)
    theta = rng.normal(size=n) * 2
    half = rng.choice([-1.0, 1.0], size=(n + 2, n)) * 0.1
    d = np.vstack([half, -half])
    if np.linalg.matrix_rank(d) < n:
        return
    g = fd_gradient(d, q(theta + d) - q(theta)[0])
    np.testing.assert_allclose(g, q.grad(theta), rtol=1e-7, atol=1e-9)


def test_fd_gradient_points_uphill_with_noise() -> None:
    q = Quadratic(1, 6, noise=0.01)
    rng = np.random.default_rng(2)
    theta = q.opt + rng.normal(size=6)
    d = rng.normal(size=(24, 6)) * 0.1
    g = fd_gradient(d, q(theta + d) - q(theta)[0])
    assert cosine(g, q.grad(theta)) > 0.8


def test_likelihood_ratio_points_uphill() -> None:
    q = Quadratic(3, 5)
    rng = np.random.default_rng(4)
    theta = q.opt + rng.normal(size=5)
    sigma = np.full(5, 0.1)
    d = rng.normal(size=(4000, 5)) * sigma
    g = likelihood_ratio_gradient(d, q(theta + d), sigma, float(q(theta)[0]))
    assert cosine(g, q.grad(theta)) > 0.95


def test_reward_weighted_step_moves_toward_the_optimum() -> None:
    q = Quadratic(5, 4)
    rng = np.random.default_rng(6)
    theta = q.opt + rng.normal(size=4)
    d = rng.normal(size=(200, 4)) * 0.2
    step = reward_weighted_step(d, q(theta + d))
    assert cosine(step, q.opt - theta) > 0.5
    assert np.all(reward_weighted_step(d, np.zeros(200)) == 0)  # all equal: no information, no move


@pytest.mark.parametrize(
    ("config", "sigma"),
    [
        (SearchConfig("fd", iterations=30, variations=8, rate=0.1, draws="sign"), 0.1),
        (SearchConfig("lr", iterations=60, variations=20, rate=0.05), 0.1),
        # no learning rate: each step is a weighted mean of variations, so sigma sets its length
        (SearchConfig("rw", iterations=60, variations=16, temperature=10.0, decay=0.95), 0.4),
    ],
    ids=["fd", "lr", "rw"],
)
def test_search_climbs_a_quadratic(config: SearchConfig, sigma: float) -> None:
    q = Quadratic(7, 3)
    start = q.opt + 2.0
    hist = search(q, start, sigma, config, np.random.default_rng(8))
    assert np.linalg.norm(hist.theta[-1] - q.opt) < 0.1 * np.linalg.norm(start - q.opt)
    assert hist.rollouts[-1] == config.iterations * (config.variations + 1)


def test_mask_holds_parameters_fixed() -> None:
    q = Quadratic(9, 4)
    mask = np.array([1.0, 0.0, 1.0, 0.0])
    hist = search(q, np.zeros(4), 0.1, SearchConfig("fd", 10, 4, 0.1), np.random.default_rng(0), mask)
    assert np.all(hist.theta[:, [1, 3]] == 0.0) and np.any(hist.theta[-1, [0, 2]] != 0.0)


def test_config_checks() -> None:
    with pytest.raises(ValueError):
        SearchConfig("sgd")
    with pytest.raises(ValueError):
        SearchConfig("fd", variations=3)  # antithetic needs pairs
    with pytest.raises(ValueError):
        SearchConfig("lr", draws="sign")


@pytest.mark.parametrize("noise", [0.0, 0.001])
def test_goal_learning_converges(noise: float) -> None:
    """Adapting only g pours within 1% of the target from every seed, and keeps the weights."""
    setup = PourSetup(noise=noise)
    learner = PourLearner(setup)
    for seed in range(4):
        run = learn(setup, METHODS["goal"], seed, learner)
        assert run.stays_within and abs(run.final_poured - setup.target) < 0.01 * setup.target
        np.testing.assert_array_equal(run.history.theta[-1, 1:], learner.theta0[1:])
        assert run.rollouts_to_within is not None and run.rollouts_to_within <= 16
