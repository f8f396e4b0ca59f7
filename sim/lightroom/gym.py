"""The light room as a Gymnasium environment, for bringing your own learner.

Observation: [left light, right light, front touch, rear touch] as the
robot's sensors read them (0..100 and 0/1). Action: 0..8, motor A mode * 3
+ motor C mode (0 forward, 1 backward, 2 stop), as on the brick. Reward:
the Tony Tank's (light change, -2 on a collision, -3 for repeating one
action more than 5 times). An episode ends when the robot reaches a light
(terminated) or at the room's time limit (truncated).

`gym.make("lightroom/LightRoom-v0", room="small", render_mode="rgb_array")`
needs no import first once the package is installed (brickrl_sim.lightroom.envs);
`gym.make_vec("lightroom/LightRoom-v0", num_envs=256)` gives
LightRoomVectorEnv, every copy a robot of one vectorised World.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .envs import register_envs
from .room import Room, load_room
from .world import World

REPEAT_LIMIT, R_COLLISION, R_REPEAT = 5, -2, -3


RENDER_MODES = ["rgb_array"]
PX_PER_M = 100


def _check_render_mode(render_mode: str | None) -> None:
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(f"render_mode {render_mode!r}: the light room draws None or 'rgb_array'")


def draw_room(room: Room, x: float, y: float, th: float) -> np.ndarray:
    """The room seen from above as an RGB picture (uint8, height x width x 3,
    PX_PER_M pixels a metre, y up): walls, boxes, each lamp with its goal
    circle, the robot with its heading."""
    h, w = max(1, round(room.height * PX_PER_M)), max(1, round(room.width * PX_PER_M))
    img = np.full((h, w, 3), 245, dtype=np.uint8)
    py, px = np.mgrid[0:h, 0:w]
    mx, my = (px + 0.5) / PX_PER_M, room.height - (py + 0.5) / PX_PER_M
    for b in room.boxes:
        img[(mx >= b.x0) & (mx <= b.x1) & (my >= b.y0) & (my <= b.y1)] = (90, 90, 90)
    for lt in room.lights:
        d = np.hypot(mx - lt.x, my - lt.y)
        img[np.abs(d - room.goal_radius) < 1.5 / PX_PER_M] = (230, 180, 0)
        img[d < 0.06] = (255, 210, 0)
    r = room.robot.radius
    d = np.hypot(mx - x, my - y)
    img[d < r] = (40, 90, 200)
    along = (mx - x) * np.cos(th) + (my - y) * np.sin(th)
    across = -(mx - x) * np.sin(th) + (my - y) * np.cos(th)
    img[(along > 0) & (along < r) & (np.abs(across) < 2 / PX_PER_M)] = (220, 30, 30)
    img[[0, -1], :] = img[:, [0, -1]] = (0, 0, 0)
    return img


class LightRoomEnv(gym.Env[np.ndarray, int]):
    metadata = {"render_modes": RENDER_MODES, "render_fps": 10}  # noqa: RUF012

    def __init__(self, room: Room | str = "default", render_mode: str | None = None) -> None:
        _check_render_mode(render_mode)
        self.render_mode = render_mode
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
        self.world = World(self.room, 1, int(self.np_random.integers(0, 2**31)))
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

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        if self.render_mode is None:
            return None
        if self.world is None:
            raise RuntimeError("call reset() before render()")
        return draw_room(self.room, float(self.world.x[0]), float(self.world.y[0]), float(self.world.th[0]))


class LightRoomVectorEnv(VectorEnv):
    """num_envs robots in one vectorised World: the same observations,
    rewards and episode ends as LightRoomEnv, each copy reset on the step
    after its episode ends (Gymnasium's next-step autoreset: that step's
    action is ignored and its reward is 0)."""

    metadata = {"render_modes": RENDER_MODES, "render_fps": 10, "autoreset_mode": AutoresetMode.NEXT_STEP}  # noqa: RUF012

    def __init__(
        self,
        num_envs: int = 1,
        room: Room | str = "default",
        render_mode: str | None = None,
        max_episode_steps: int | None = None,
    ) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs {num_envs}: at least 1")
        _check_render_mode(render_mode)
        self.num_envs, self.render_mode = num_envs, render_mode
        self.room = load_room(room) if isinstance(room, str) else room
        self.single_observation_space = spaces.Box(0, 100, shape=(4,), dtype=np.int64)
        self.single_action_space = spaces.Discrete(9)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        own = max(1, round(self.room.time_limit / self.room.robot.period))
        self._limit = own if max_episode_steps is None else min(own, max_episode_steps)
        self.world: World | None = None

    def _obs(self) -> tuple[np.ndarray, np.ndarray]:
        assert self.world is not None
        s = self.world.sense()
        return np.stack([s.left, s.right, s.front, s.rear], axis=1), (s.left + s.right) // 2

    def reset(
        self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed if isinstance(seed, int) or seed is None else seed[0])
        n = self.num_envs
        self.world = World(self.room, n, int(self.np_random.integers(0, 2**31)))
        self._t = np.zeros(n, dtype=np.int64)
        self._last = np.full(n, -1, dtype=np.int64)
        self._run = np.zeros(n, dtype=np.int64)
        self._done = np.zeros(n, dtype=bool)
        obs, self._light = self._obs()
        return obs, {}

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        if self.world is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(actions, dtype=np.int64).reshape(self.num_envs)
        if a.min() < 0 or a.max() > 8:
            raise ValueError(f"actions must be 0..8 (got {a.min()}..{a.max()})")
        again = self._done
        a = np.where(again, 8, a)  # stop: the robots being reset stay where they are
        self._run = np.where(a == self._last, self._run + 1, 1)
        self._last = a
        self.world.step(a // 3, a % 3)
        if again.any():
            self.world.reset(again)
            self._t[again] = 0
            self._last[again] = -1
            self._run[again] = 0
        self._t += ~again
        obs, light = self._obs()
        reward = (light - self._light).astype(np.float64)
        self._light = light
        reward += np.where((obs[:, 2] | obs[:, 3]) != 0, R_COLLISION, 0)
        reward += np.where(self._run > REPEAT_LIMIT, R_REPEAT, 0)
        terminated = self.world.found() & ~again
        truncated = (self._t >= self._limit) & ~terminated & ~again
        reward[again] = 0.0
        self._done = terminated | truncated
        return obs, reward, terminated, truncated, {"t": self._t * self.room.robot.period}

    def render(self) -> tuple[np.ndarray, ...] | None:
        if self.render_mode is None or self.world is None:
            return None
        w = self.world
        return tuple(draw_room(self.room, float(w.x[i]), float(w.y[i]), float(w.th[i])) for i in range(w.n))


# gym.make("lightroom/LightRoom-v0", room="small"): registered here too, for
# a checkout that is not installed (brickrl_sim.lightroom.envs has the one definition).
register_envs()
