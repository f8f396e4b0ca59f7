"""The pouring task as a Gymnasium environment, for bringing your own learner.

One step is one control period (dt): the action is the commanded tilt angle (rad, clipped to
[0, theta_max]); the observation is [tilt, scale reading (kg), elapsed fraction of the episode].
After `horizon` steps the container is righted and left to settle exactly as `pour` does, and
the episode ends (truncated) with the only nonzero reward, J = -(relative error of the final
reading)^2. The scale's noise, if any, is drawn from the environment's seeded generator.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .task import PourConfig, PouringTask, episode_angles


class PouringEnv(gym.Env[np.ndarray, np.ndarray]):
    metadata = {"render_modes": []}  # noqa: RUF012

    def __init__(self, target: float = 0.2, horizon: int = 400, config: PourConfig | None = None) -> None:
        self.task = PouringTask(target, config or PourConfig())
        self.horizon = horizon
        cfg = self.task.config
        hi = np.array([cfg.container.theta_max, cfg.fill * 2, 1.0])
        self.observation_space = spaces.Box(np.zeros(3), hi, dtype=np.float64)
        self.action_space = spaces.Box(0.0, cfg.container.theta_max, shape=(1,), dtype=np.float64)
        self._vol = 0.0

    def _landed(self) -> float:
        f = self.task.config.fall_steps
        return self._out[-1 - f] if len(self._out) > f else 0.0

    def _obs(self) -> np.ndarray:
        cfg = self.task.config
        reading = float(cfg.scale.read(np.array([self._landed()]), self.np_random)[0])
        return np.array([self._angle, reading, self._t / self.horizon])

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        cfg = self.task.config
        self._vol = cfg.fill / cfg.density
        self._angle, self._t, self._out, self._angles = 0.0, 0, [0.0], []
        return self._obs(), {}

    def _advance(self, angle: float) -> None:
        cfg = self.task.config
        self._vol = float(cfg.container.step(np.array([self._vol]), np.array([angle]), cfg.dt)[0])
        self._out.append(cfg.fill - self._vol * cfg.density)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        if not self._out:
            raise RuntimeError("call reset() before step()")
        cfg = self.task.config
        self._angle = float(
            np.clip(np.asarray(action, dtype=np.float64).reshape(-1)[0], 0, cfg.container.theta_max)
        )
        self._angles.append(self._angle)
        self._advance(self._angle)
        self._t += 1
        if self._t < self.horizon:
            return self._obs(), 0.0, False, False, {}
        tail = episode_angles(np.array(self._angles), cfg)[0, len(self._angles) :]
        for a in tail:
            self._advance(float(a))
        self._angle = 0.0
        obs = self._obs()
        poured = self._out[-1]
        reward = float(self.task.returns(np.array([obs[1]]))[0])
        return obs, reward, False, True, {"poured": poured}


# gym.make("pouring/Pour-v0", target=0.2) once brickrl_sim.pouring.gym is imported
gym.register(id="pouring/Pour-v0", entry_point="brickrl_sim.pouring.gym:PouringEnv")
