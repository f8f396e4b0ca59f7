"""The pouring simulator (sim/pouring), learning to pour from several seeds, and `brickrl pour`."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import brickrl_sim.pouring.gym  # noqa: F401  (registers pouring/Pour-v0)
from brickrl.cli.main import main
from brickrl.primitives.pour_learning import METHODS, PourLearner, PourSetup, learn
from brickrl_sim.pouring import Container, PourConfig, PouringTask, Scale, pour

BOX = Container()


def hold(angle: float, seconds: float = 4.0, dt: float = 0.01) -> np.ndarray:
    return np.full(round(seconds / dt), angle)


def test_capacity_geometry() -> None:
    assert BOX.capacity(np.array(0.0)) == pytest.approx(BOX.volume)
    corner = np.arctan(BOX.height / BOX.width)  # the surface through the lip meets the far corner
    left, right = BOX.capacity(np.array([corner - 1e-9, corner + 1e-9]))
    assert left == pytest.approx(right) == pytest.approx(BOX.volume / 2)
    th = np.linspace(0, BOX.theta_max, 200)
    assert np.all(np.diff(BOX.capacity(th)) < 0)


@settings(max_examples=40, deadline=None)
@given(st.floats(0.08, 0.95))  # below 7% the lip is reached only past theta_max
def test_pouring_starts_where_the_capacity_is_the_fill(share: float) -> None:
    v = share * BOX.volume
    assert BOX.capacity(np.array(BOX.pour_start(v))) == pytest.approx(v, rel=1e-9)


def test_weir_step_matches_fine_integration() -> None:
    """The exact per-step solution against explicit Euler at 10 us, at a fixed angle."""
    v0, th, t = 3.5e-4, np.array(1.2), 0.5
    coarse = BOX.step(np.array(v0), th, t)
    cap, k = BOX.capacity(th), BOX.weir_k(th)
    e = v0 - cap
    for _ in range(50_000):
        e -= k * e**1.5 * 1e-5
    assert e > 0 and coarse - cap == pytest.approx(e, rel=1e-3)


def test_mass_is_conserved_and_lands_late() -> None:
    cfg = PourConfig()
    res = pour(hold(1.2), cfg)
    assert 0 < res.poured[0] < cfg.fill
    assert np.all(np.diff(res.landed[0]) >= 0)
    assert res.landed[0, -1] == pytest.approx(res.poured[0])
    first = int(np.argmax(res.landed[0] > 0))
    started = int(np.argmax(res.angle[0] > BOX.pour_start(cfg.fill / cfg.density)))
    assert first - started >= cfg.fall_steps


def test_no_pour_below_the_lip_and_more_when_tilted_more() -> None:
    start = BOX.pour_start(0.4 / 1000)
    assert pour(hold(start - 0.01)).poured[0] == 0.0
    masses = pour(np.stack([hold(a) for a in np.linspace(start + 0.05, 1.4, 6)])).poured
    assert np.all(np.diff(masses) > 0)


def test_scale_noise_and_resolution() -> None:
    clean = Scale(noise=0.0, resolution=1e-4)
    assert clean.read(np.array([0.12345]), None)[0] == pytest.approx(0.1234)
    noisy = Scale(noise=1e-3, resolution=1e-4)
    readings = noisy.read(np.full(4000, 0.2), np.random.default_rng(0))
    assert np.std(readings) == pytest.approx(1e-3, rel=0.05) and np.mean(readings) == pytest.approx(
        0.2, abs=1e-4
    )
    with pytest.raises(ValueError):
        noisy.read(np.array([0.2]), None)


def test_gym_env_pours_as_pour_does() -> None:
    learner = PourLearner(PourSetup())
    ang = learner.angles(learner.theta0)[0]
    env = gym.make("pouring/Pour-v0", horizon=len(ang))
    env.reset(seed=0)
    for a in ang:
        obs, reward, terminated, truncated, info = env.step(np.array([a]))
    assert truncated and not terminated
    assert info["poured"] == pytest.approx(learner.poured(learner.theta0)[0], rel=1e-12)
    assert reward == pytest.approx(float(PouringTask().returns(np.array([obs[1]]))[0]))


@pytest.mark.parametrize("method", ["fd", "rw"])
@pytest.mark.parametrize("noise", [0.0, 0.001])
def test_pouring_converges_from_several_seeds(method: str, noise: float) -> None:
    setup = PourSetup(noise=noise)
    learner = PourLearner(setup)
    for seed in (21, 22, 23):
        run = learn(setup, METHODS[method], seed, learner)
        assert run.rollouts_to_within is not None, f"seed {seed} never within 1%"
        assert abs(run.final_poured - setup.target) < 0.01 * setup.target


def test_the_demonstration_alone_misses() -> None:
    """Learning has work to do: the demonstrated tilt pours well short of the target."""
    learner = PourLearner(PourSetup())
    assert learner.poured(learner.theta0)[0] < 0.5 * learner.setup.target


def test_cli_pour_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(
        ["pour", "--methods", "goal", "--seeds", "2", "--noise", "0,1", "--out", str(tmp_path), "--json"]
    )
    assert rc == 0
    doc = json.loads(capsys.readouterr().out)
    assert [r["noise_g"] for r in doc["results"]] == [0.0, 1.0]
    assert all(r["spread"]["reached"] == 2 for r in doc["results"])
    for pic in doc["pictures"]:
        assert Path(pic).stat().st_size > 10_000
    assert json.loads((Path(doc["out"]) / "results.json").read_text())["target_g"] == 200.0


def test_cli_pour_rejects_bad_options(tmp_path: Path) -> None:
    assert main(["pour", "--methods", "sgd", "--out", str(tmp_path)]) == 2
    assert main(["pour", "--target", "500", "--out", str(tmp_path)]) == 1
