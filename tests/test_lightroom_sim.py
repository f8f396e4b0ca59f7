"""The simulated room: rooms from files, physics, sensors, the Gymnasium env."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from brickrl_sim.lightroom import World, load_room, room_names
from brickrl_sim.lightroom.gym import LightRoomEnv


def test_shipped_rooms_load() -> None:
    assert {"default", "small", "two_lamps"} <= set(room_names())
    for name in room_names():
        room = load_room(name)
        World(room, 5, seed=1)  # every room has free starts


def test_bad_room_files_are_named(tmp_path: Path) -> None:
    p = tmp_path / "r.toml"
    p.write_text("width = 3\nheigth = 2\n")
    with pytest.raises(ValueError, match=r"unknown key.*heigth"):
        load_room(str(p))
    p.write_text("width = = 3")
    with pytest.raises(ValueError, match="not valid TOML"):
        load_room(str(p))
    p.write_text("[[lights]]\nx = 9\ny = 1\n")
    with pytest.raises(ValueError, match="outside the room"):
        load_room(str(p))
    with pytest.raises(ValueError, match="no room named 'nope'"):
        load_room("nope")


def test_same_seed_same_run_different_seed_different_run() -> None:
    room = load_room("default")
    runs = []
    for seed in (1, 1, 2):
        w = World(room, 3, seed)
        for _ in range(50):
            s = w.sense()
            w.step(np.array([0, 2, 1]), np.array([0, 0, 1]))
        runs.append((w.x.copy(), s.left.copy()))
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])
    assert not np.array_equal(runs[0][0], runs[2][0])


def test_robot_drives_turns_and_bumps() -> None:
    room = load_room("small")
    w = World(room, 1, 1)
    w.x[:], w.y[:], w.th[:] = 0.5, 0.6, 0.0
    w.step(np.array([0]), np.array([0]))
    assert 0.51 < w.x[0] < 0.54 and abs(w.y[0] - 0.6) < 0.01  # 2.5 cm forward
    th = w.th[0]
    w.step(np.array([2]), np.array([0]))  # right wheel only: turn left
    assert w.th[0] > th
    w.th[:] = np.pi  # face the west wall and drive into it
    hits = 0
    for _ in range(40):
        w.step(np.array([0]), np.array([0]))
        hits += int(w.front[0])
    assert hits > 10 and w.x[0] >= room.robot.radius - 1e-9
    assert w.rear[0] == 0
    w.step(np.array([1]), np.array([1]))  # backing away: no contact
    assert w.front[0] == 0


def test_light_sensors_see_the_light_side_and_distance() -> None:
    room = load_room("small")  # lamp at (1.4, 1.0)
    w = World(room, 2, 1)
    w.x[:] = [0.3, 1.1]
    w.y[:] = [1.0, 1.0]
    w.th[:] = [0.0, 0.0]
    s = w.sense()
    assert s.left[1] > s.left[0] and s.right[1] > s.right[0]  # nearer is brighter
    w.th[:] = [np.pi / 2, np.pi / 2]  # facing north: the lamp is to the right
    s = w.sense()
    assert s.right[1] > s.left[1]
    assert np.all((s.left >= 0) & (s.left <= 100))


def test_gymnasium_env() -> None:
    env = LightRoomEnv("small")
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    total, steps = 0.0, 0
    for _ in range(1000):
        _, r, term, trunc, _ = env.step(int(env.action_space.sample()))
        total += r
        steps += 1
        if term or trunc:
            break
    assert steps <= env._limit
    with pytest.raises(ValueError, match=r"not one of 0\.\.8"):
        env.step(12)


@pytest.mark.parametrize("name", ["default", "two_lamps", "small"])
def test_one_robot_world_is_the_vectorised_world(name: str) -> None:
    from brickrl_sim.lightroom.world1 import OneRobotWorld

    room = load_room(name)
    a, b = World(room, 1, 5), OneRobotWorld(room, 5)
    rng = np.random.default_rng(2)
    for _ in range(2000):
        sa, sb = a.sense(), b.sense()
        assert (sa.left[0], sa.right[0], sa.front[0], sa.rear[0]) == (
            sb.left[0],
            sb.right[0],
            sb.front[0],
            sb.rear[0],
        )
        m = rng.integers(0, 3, 2)
        a.step(m[:1], m[1:])
        b.step(m[:1], m[1:])
        assert abs(a.x[0] - b.x[0]) < 1e-12 and abs(a.th[0] - b.th[0]) < 1e-12
        if a.found()[0] != b.found()[0]:
            raise AssertionError("found() differs")
        done = a.found()
        a.reset(done)
        b.reset(done)


def test_registered_with_gymnasium() -> None:
    import gymnasium as gym

    import brickrl_sim.lightroom.gym  # noqa: F401  (registers the id)

    env = gym.make("lightroom/LightRoom-v0", room="small")
    obs, _ = env.reset(seed=1)
    assert obs.shape == (4,)
    _, _, _, _, info = env.step(0)
    assert info["t"] == pytest.approx(0.1)
    env.close()
