"""Discrete DMPs: regression recovers the weights that made a trajectory, reproduction, new
goals and durations, and the fixed-point playback against the float form."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from brickrl.primitives import dmp_fixed
from brickrl.primitives.dmp import DMP, DMPConfig, fit, fit_error
from brickrl.primitives.pour_learning import PourLearner, PourSetup, demonstration

# The fixed-point playback's stated bound: within 0.5% of |g - y0| of the float form, for
# |g - y0| >= 0.2, |w| <= 500, tau 0.5..5 s at 10 ms steps (bench/results/pouring.md: 0.2% worst
# of 200 such primitives, 0.01% for the pouring primitive).
FIXED_BOUND = 0.005


def primitive(seed: int, n_kernels: int = 12) -> DMP:
    rng = np.random.default_rng(seed)
    y0 = float(rng.uniform(-1, 1))
    g = y0 + float(rng.choice([-1, 1]) * rng.uniform(0.2, 2.0))
    tau = round(float(rng.uniform(0.5, 5.0)), 2)  # whole 10 ms steps: the samples span exactly tau
    return DMP(y0, g, rng.uniform(-500, 500, n_kernels), tau, DMPConfig(n_kernels))


def test_standard_constants() -> None:
    c = DMPConfig()
    assert c.alpha_z == 25.0 and c.beta_z == c.alpha_z / 4 and c.alpha_x == 2.0
    assert c.centres[0] == 1.0 and np.isclose(c.centres[-1], np.exp(-c.alpha_x))


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(4, 24))
def test_regression_recovers_known_weights(seed: int, n_kernels: int) -> None:
    known = primitive(seed, n_kernels)
    tr = known.rollout(dt=0.002)
    got = fit(tr.t, tr.y, known.config, dy=tr.dy, ddy=tr.ddy, g=known.g)
    assert got.y0 == known.y0 and got.tau == pytest.approx(known.tau)
    np.testing.assert_allclose(got.w, known.w, atol=1e-6 * np.abs(known.w).max())


def test_regression_from_positions_alone() -> None:
    """Differentiating the samples themselves (1 ms) still lands within 2% of the weights."""
    known = primitive(7)
    tr = known.rollout(dt=0.001)
    got = fit(tr.t, tr.y, known.config, g=known.g)
    assert np.abs(got.w - known.w).max() < 0.02 * np.abs(known.w).max()


def test_demonstration_fit_error() -> None:
    t, y = demonstration()
    dmp = fit(t, y, DMPConfig(n_kernels=10))
    rms, worst = fit_error(dmp, t, y)
    assert worst < 3e-3 and rms < 1.5e-3  # rad, on a 1.1 rad tilt


def test_new_goal_scales_the_shape_exactly() -> None:
    dmp = primitive(3)
    a = dmp.rollout(0.01, dmp.tau * 2)
    new = dmp.with_goal(dmp.y0 + 1.7 * (dmp.g - dmp.y0)).rollout(0.01, dmp.tau * 2)
    np.testing.assert_allclose(new.y - dmp.y0, 1.7 * (a.y - dmp.y0), atol=1e-9)


def test_new_duration_stretches_time_exactly() -> None:
    dmp = primitive(4)
    a = dmp.rollout(0.01)
    b = dmp.with_duration(dmp.tau * 2).rollout(0.02)
    np.testing.assert_allclose(b.y, a.y, atol=1e-12)
    assert b.t[-1] == pytest.approx(2 * a.t[-1])


def test_goal_is_reached() -> None:
    dmp = primitive(5)
    end = dmp.rollout(0.01, dmp.tau * 4).y[-1]
    assert abs(end - dmp.g) < 0.01 * abs(dmp.g - dmp.y0)


@settings(max_examples=12, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_fixed_point_within_its_bound(seed: int) -> None:
    dmp = primitive(seed, 20)
    _, rel = dmp_fixed.error(dmp, 0.01, dmp.tau * 1.5)
    assert rel < FIXED_BOUND


def test_fixed_point_pouring_primitive() -> None:
    learner = PourLearner(PourSetup())
    q = dmp_fixed.quantise(learner.dmp, 0.01)
    words = q.words()
    assert words.dtype == np.int16 and len(words) == 12 + 3 * learner.dmp.config.n_kernels
    _, rel = dmp_fixed.error(learner.dmp, 0.01, 4.0)
    assert rel < 5e-4


def test_fixed_point_differs_when_a_weight_does() -> None:
    """The comparison can see a one-weight change of 2% of the weights' range."""
    dmp = primitive(11, 20)
    q = dmp_fixed.quantise(dmp, 0.01)
    n = round(dmp.tau / 0.01)
    w = q.w.copy()
    w[5] += int(0.02 * np.abs(w).max())
    bent = dmp_fixed.play(dmp_fixed.FixedDMP(**{**q.__dict__, "w": w}), n)
    assert np.abs(bent - dmp.rollout(0.01).y).max() > FIXED_BOUND * abs(dmp.g - dmp.y0) / 5
