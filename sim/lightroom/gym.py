"""The light room as a Gymnasium environment, for bringing your own learner.

Observation: [left light, right light, front touch, rear touch] as the
robot's sensors read them (0..100 and 0/1). Action: 0..8, motor A mode * 3
+ motor C mode (0 forward, 1 backward, 2 stop), as on the brick. Reward:
the Tony Tank's (light change, -2 on a collision, -3 for repeating one
action more than 5 times). An episode ends when the robot reaches a light
(terminated) or at the room's time limit (truncated).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .room import Room, load_room
from .world import World
from .world1 import OneRobotWorld

REPEAT_LIMIT, R_COLLISION, R_REPEAT = 5, -2, -3


class LightRoomEnv(gym.Env[np.ndarray, int]):
    metadata = {"render_modes": []}  # noqa: RUF012

    def __init__(self, room: Room | str = "default") -> None:
        self.room = load_room(room) if isinstance(room, str) else room
        self.observation_space = spaces.Box(0, 100, shape=(4,), dtype=np.int64)
        self.action_space = spaces.Discrete(9)
        self.world: World | None = None  # one robot: the plain-float world
        self._limit = max(1, round(self.room.time_limit / self.room.robot.period))

    def _obs(self) -> tuple[np.ndarray, float]:
        assert self.world is not None
        s = self.world.sense()
        obs = np.array([s.left[0], s.right[0], s.front[0], s.rear[0]], dtype=np.int64)
        return obs, float((s.left[0] + s.right[0]) // 2)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.world = OneRobotWorld(self.room, int(self.np_random.integers(0, 2**31)))
        self._t, self._last_action, self._run = 0, -1, 0
        obs, self._light = self._obs()
        return obs, {"t": 0.0}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict]:
        if self.world is None:
            raise RuntimeError("call reset() before step()")
        if not self.action_space.contains(int(action)):
            raise ValueError(f"action {action} is not one of 0..8")
        a = int(action)
        self._run = self._run + 1 if a == self._last_action else 1
        self._last_action = a
        self.world.step(np.array([a // 3]), np.array([a % 3]))
        self._t += 1
        obs, light = self._obs()
        reward = light - self._light
        self._light = light
        if obs[2] or obs[3]:
            reward += R_COLLISION
        if self._run > REPEAT_LIMIT:
            reward += R_REPEAT
        terminated = bool(self.world.found()[0])
        truncated = self._t >= self._limit and not terminated
        return obs, float(reward), terminated, truncated, {"t": self._t * self.room.robot.period}


# gym.make("lightroom/LightRoom-v0", room="small") once lightroom.gym is imported
gym.register(id="lightroom/LightRoom-v0", entry_point="lightroom.gym:LightRoomEnv")
