"""The simulated room: rooms from files, physics, sensors, the Gymnasium env."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from brickrl_sim.lightroom import World, load_room, room_names
from brickrl_sim.lightroom.gym import LightRoomEnv
from brickrl_sim.lightroom.tiled import TiledWorld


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
def test_one_robot_and_many_are_the_same_model(name: str) -> None:
    """World steps one robot in plain floats and many in numpy, through the
    same formulas (physics.py): on the same poses, modes and draws the two
    evaluations agree to rounding, robot by robot (boxes, walls, lamps)."""
    from brickrl_sim.lightroom import physics

    room = load_room(name)
    lights = [(lt.x, lt.y, lt.intensity) for lt in room.lights]
    rng = np.random.default_rng(7)
    n = 3000
    # poses all over the room, walls and box edges included, and slips
    x = rng.uniform(-0.05, room.width + 0.05, n)
    y = rng.uniform(-0.05, room.height + 0.05, n)
    th = rng.uniform(-np.pi, np.pi, n)
    a, c = rng.integers(0, 3, n), rng.integers(0, 3, n)
    za, zc = rng.standard_normal(n), rng.standard_normal(n)
    vl, vr = physics.wheel_speeds(physics.VECTOR, room.robot, a, c, za, zc)
    many = physics.drive(physics.VECTOR, room, x, y, th, vl, vr)
    seen = light_seen = 0
    for i in range(n):
        vl1, vr1 = physics.wheel_speeds(physics.SCALAR, room.robot, int(a[i]), int(c[i]), za[i], zc[i])
        one = physics.drive(physics.SCALAR, room, float(x[i]), float(y[i]), float(th[i]), vl1, vr1)
        assert abs(one[0] - many[0][i]) < 1e-12 and abs(one[1] - many[1][i]) < 1e-12
        assert abs(one[2] - many[2][i]) < 1e-12 or abs(abs(one[2] - many[2][i]) - 2 * np.pi) < 1e-12
        assert (bool(one[3]), bool(one[4])) == (bool(many[3][i]), bool(many[4][i]))
        seen += bool(one[3]) or bool(one[4])
        for off in (0.6, -0.6):
            l1 = physics.light(physics.SCALAR, room, lights, float(x[i]), float(y[i]), float(th[i]), off)
            ln = physics.light(physics.VECTOR, room, lights, x[i : i + 1], y[i : i + 1], th[i : i + 1], off)[
                0
            ]
            assert abs(l1 - ln) < 1e-9
            light_seen += l1 > room.ambient + 1
    assert seen > 50 and light_seen > n, (
        seen,
        light_seen,
    )  # bumpers closed and lamps seen, not only empty floor
    # and a world of one robot runs the same trajectory as the first of a tiled pair
    w1 = World(room, 1, 5)
    w2 = TiledWorld(room, 1, 2, 5)
    for k in range(1500):
        s1, s2 = w1.sense(), w2.sense()
        assert (s1.left[0], s1.right[0], s1.front[0], s1.rear[0]) == (
            s2.left[0],
            s2.right[0],
            s2.front[0],
            s2.rear[0],
        )
        m = [k % 3], [(k // 3) % 3]
        w1.step(*m)
        w2.step(m[0] * 2, m[1] * 2)
        assert abs(w1.x[0] - w2.x[0]) < 1e-9 and abs(w1.y[0] - w2.y[0]) < 1e-9
        done = w1.found()
        assert done[0] == w2.found()[0]
        w1.reset(done)
        w2.reset(np.repeat(done, 2))


def test_registered_with_gymnasium() -> None:
    import gymnasium as gym

    import brickrl_sim.lightroom.gym  # noqa: F401  (registers the id)

    env = gym.make("lightroom/LightRoom-v0", room="small")
    obs, _ = env.reset(seed=1)
    assert obs.shape == (4,)
    _, _, _, _, info = env.step(0)
    assert info["t"] == pytest.approx(0.1)
    env.close()
