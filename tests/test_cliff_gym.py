"""brickrl.tasks.cliff's vectorised cliff walking steps exactly like gymnasium's
CliffWalking-v1 (bench/cliff_gym.py relies on it)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from brickrl.tasks import cliff


def _gym_step(env: gym.Env, s: int, a: int) -> tuple[int, int, bool]:
    env.unwrapped.s = s  # type: ignore[attr-defined]
    s2, r, term, trunc, _ = env.step(a)
    assert not trunc
    return int(s2), int(r), bool(term)


def test_every_pair_matches_gymnasium() -> None:
    env = gym.make("CliffWalking-v1")
    start, _ = env.reset(seed=0)
    assert start == cliff.START
    u = env.unwrapped
    assert (u.observation_space.n, u.action_space.n) == (cliff.N_STATES, cliff.N_ACTIONS)  # type: ignore[attr-defined]
    s = np.repeat(np.arange(cliff.N_STATES), cliff.N_ACTIONS)
    a = np.tile(np.arange(cliff.N_ACTIONS), cliff.N_STATES)
    s2, r = cliff.move(s, a)
    for i in range(len(s)):
        assert _gym_step(env, int(s[i]), int(a[i])) == (s2[i], r[i], s2[i] == cliff.GOAL), (s[i], a[i])


def test_random_walks_match_gymnasium() -> None:
    """Random actions from the start, the agent's own states: cliff resets, goal ends."""
    rng = np.random.default_rng(7)
    env = gym.make("CliffWalking-v1")
    obs, _ = env.reset(seed=7)
    s = np.array([obs])
    falls = goals = 0
    for a in rng.integers(0, cliff.N_ACTIONS, 5000).tolist():
        want_s, want_r = cliff.move(s, np.array([a]))
        obs, r, term, trunc, _ = env.step(a)
        assert (obs, r, term, trunc) == (want_s[0], want_r[0], want_s[0] == cliff.GOAL, False)
        falls += r == -100
        s = want_s
        if term:
            goals += 1
            obs, _ = env.reset()
            s = np.array([obs])
    assert falls > 0 and goals > 0
