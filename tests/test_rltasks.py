"""sim/rltasks: the walks the float64 learners see are the C batch runner's
walks, the ball in a cup's boxes are the lecture's 342, its rewards the
lecture's."""

from __future__ import annotations

import numpy as np

from brickrl.core.mirror_trace import Rng
from brickrl_sim.rltasks import cup, walk


def _c_walk(n: int, count: int, seed: int) -> list[tuple[list[int], bool]]:
    """The walk of trace_shim.c's qv_random_walk, with the core's PRNG."""
    rng, out = Rng(seed), []
    for _ in range(count):
        s, states = n // 2, [n // 2]
        while True:
            if rng.draw() >> 31:
                if s + 1 == n:
                    out.append((states, True))
                    break
                s += 1
            else:
                if s == 0:
                    out.append((states, False))
                    break
                s -= 1
            states.append(s)
    return out


def test_float_walks_are_the_c_runner_walks() -> None:
    for w in (walk.WALK5, walk.WALK19):
        assert walk.episodes(w, 30, 1234) == _c_walk(w.n, 30, 1234)


def test_true_values_and_td_converges() -> None:
    assert np.allclose(walk.WALK5.true_values(), np.arange(1, 6) / 6)
    assert np.allclose(walk.WALK19.true_values(), np.arange(-9, 10) / 10)
    eps = walk.episodes(walk.WALK5, 300, 5)
    v = walk.td_lambda(walk.WALK5, eps, np.array([0.05]), np.array([0.0]))[-1, 0]
    assert walk.rms(v, walk.WALK5.true_values()) < 0.08


def test_cup_boxes_and_rewards_are_the_lecture_s() -> None:
    assert cup.N_STATES == 342
    rng = np.random.default_rng(3)
    n = 20_000
    x, xd = rng.uniform(-0.1, 0.7, n), rng.uniform(-3, 3, n)
    s = cup.box(x, xd, rng.uniform(-10, 10, n), rng.uniform(-5, 5, n))
    assert s.min() >= 0 and s.max() < 342 and len(np.unique(s)) == 342
    env = cup.Cup(3, seed=1)
    env.x[:] = [0.3, 0.7, 0.3]
    env.xd[:] = [0.0, 2.0, 0.0]
    env.th[:] = [np.pi, 0.0, 1.0]
    env.thd[:] = [0.0, 0.0, 0.0]
    r, term, caught, _ = env.step(np.array([2, 2, 2]))
    assert caught[0] and r[0] == 1000.0  # in the cup
    assert term[1] and not caught[1] and r[1] == -500.0 - 5 * abs(env.xd[1])  # off the rail
    assert not term[2] and np.isclose(r[2], cup.wrap(env.th[2:3])[0] ** 2)  # theta squared


def test_cup_catch_is_the_lecture_s_top_box_and_epsilon_decays() -> None:
    # "near D1 at low angular velocity" is the box the learner sees there: angle box 180 degrees
    # (170 .. 190), angular-velocity box 0 (|theta'| < 0.75, nearest 0 of -1.5, 0, 1.5)
    cfg = cup.CupConfig()
    th = np.array([np.pi - 0.17, np.pi + 0.17, np.pi - 0.18, np.pi, np.pi])
    thd = np.array([0.0, 0.0, 0.0, 0.74, 0.76])
    env = cup.Cup(5, cfg, seed=2)
    env.th[:], env.thd[:] = th, thd
    boxes = cup.box(env.x, env.xd, th, thd)
    _, _, caught, _ = env.step(np.full(5, 2))
    in_box = (boxes // 3 % cup.N_THETA == cup.N_THETA // 2) & (boxes % 3 == 1)
    assert list(in_box) == [True, True, False, True, False]
    assert list(caught) == [True, True, False, True, False]
    fresh = cup.Cup(4, cfg, seed=3)
    assert np.all(fresh.th == 0.0) and np.all(fresh.thd == 0.0)  # the ball starts hanging at rest
    e = cup.epsilon_at([0, 300, 600, 900], 0.05, 600)
    assert np.allclose(e, [0.05, 0.025, 0.0, 0.0])
