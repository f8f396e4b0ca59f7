"""The light room in Gymnasium: the registered spec, render modes, and the
vectorised entry point (tests/test_package.py checks that an installed
package needs no import for gym.make)."""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import brickrl_sim.lightroom.gym as lg
from brickrl_sim.lightroom.envs import ENV_ID


def test_the_spec_names_its_episode_limit_and_vector_entry_point() -> None:
    spec = gym.spec(ENV_ID)
    assert spec.max_episode_steps == 600  # the default room: 60 s at 10 steps a second
    assert spec.vector_entry_point == "brickrl_sim.lightroom.gym:LightRoomVectorEnv"


def test_render_modes() -> None:
    env = gym.make(ENV_ID, room="small")
    env.reset(seed=1)
    assert env.render() is None
    env = gym.make(ENV_ID, room="two_lamps", render_mode="rgb_array")
    env.reset(seed=1)
    img = env.render()
    assert img.dtype == np.uint8 and img.shape == (300, 400, 3)
    assert (img == (40, 90, 200)).all(axis=2).any(), "the robot is drawn"
    assert (img == (255, 210, 0)).all(axis=2).sum() > 2 * 50, "both lamps are drawn"
    with pytest.raises(ValueError, match="render_mode 'human'"):
        lg.LightRoomEnv(render_mode="human")
    check_env(gym.make(ENV_ID, room="small", render_mode="rgb_array").unwrapped, skip_render_check=False)


def test_the_vector_env_ends_and_resets_episodes_as_gymnasium_expects() -> None:
    v = gym.make_vec(ENV_ID, num_envs=16, vectorization_mode="vector_entry_point", room="small")
    assert isinstance(v, lg.LightRoomVectorEnv)
    obs, _ = v.reset(seed=3)
    assert obs.shape == (16, 4) and v.observation_space.contains(obs)
    rng = np.random.default_rng(0)
    done = np.zeros(16, dtype=bool)
    ends = 0
    for _ in range(900):
        obs, reward, term, trunc, _ = v.step(rng.integers(0, 9, 16))
        assert v.observation_space.contains(obs)
        # the step after an end is the reset: no reward, no end
        assert not (term[done] | trunc[done]).any() and (reward[done] == 0).all()
        done = term | trunc
        ends += int(done.sum())
        assert not (term & trunc).any()
    assert ends > 16, "episodes end (the small room's limit is 400 steps)"
    with pytest.raises(ValueError, match=r"0\.\.8"):
        v.step(np.full(16, 9))


def test_the_vector_env_beats_gymnasiums_sync_vector_env_of_copies() -> None:
    n, rng = 256, np.random.default_rng(1)

    def rate(env: gym.vector.VectorEnv, steps: int) -> float:
        env.reset(seed=0)
        acts = rng.integers(0, 9, (steps, n))
        t0 = time.perf_counter()
        for a in acts:
            env.step(a)
        return steps * n / (time.perf_counter() - t0)

    fast = rate(gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point"), 200)
    slow = rate(gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="sync"), 10)
    assert fast > 5 * slow, f"vectorised {fast:,.0f} steps/s, sync copies {slow:,.0f}"


def test_the_installed_hook_registers_on_gymnasiums_import_and_not_before() -> None:
    """What the wheel's brickrl_sim-gym.pth runs at start-up (here by hand:
    an editable install has no .pth)."""
    import subprocess
    import sys

    code = (
        "import brickrl_sim._gym_hook, importlib.util, sys\n"
        "assert importlib.util.find_spec('gymnasium') is not None  # a check, not an import\n"
        "assert not {'gymnasium', 'brickrl_sim.lightroom', 'numpy'} & set(sys.modules)\n"
        "import gymnasium as gym\n"
        "env = gym.make('lightroom/LightRoom-v0', room='small')\n"
        "print(env.spec.max_episode_steps, type(env.unwrapped).__name__)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == ["600", "LightRoomEnv"]
