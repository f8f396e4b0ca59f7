"""The light seeker's brains, each deciding motor modes from the sensors
of many robots at once: the mirror (VecQCore + the task), the real C apps
in-process (libbrick.so's tony_batch), and the two baselines."""

from __future__ import annotations

import ctypes

import numpy as np
import numpy.typing as npt

from brickrl.core import fixedpoint as fp
from brickrl.core.mirror_vec import VecQCore
from brickrl.protocol.cbrick import lib as brick_lib
from brickrl.tasks import reflex
from brickrl.tasks.app_loop import APP_TOLERANCE
from brickrl.tasks.registry import REFLEX_ID, TASKS, TaskSpec
from brickrl.tasks.tony import ACTIONS, BWD, FWD, STOP
from brickrl_sim.lightroom.world import Sense

B = npt.NDArray[np.bool_]
Ints = npt.NDArray[np.int64]


class MirrorBrain:
    """The Python mirror of the brick: bit-exact with the C app. `tables`
    (one per learner, or one for all) start the learners from a table
    instead of an empty one."""

    def __init__(
        self,
        n: int,
        params: fp.Params,
        seeds: npt.ArrayLike,
        task: TaskSpec = TASKS["tony"],
        tables: npt.ArrayLike | None = None,
    ) -> None:
        self.spec = task
        self.core = VecQCore(
            n,
            task.n_states,
            task.n_actions,
            params.algo,
            params.rounding,
            params.alpha,
            params.gamma,
            params.epsilon,
            seeds,
        )
        if tables is not None:
            self.core.q[:] = as_tables(tables, task)
        self.task = task.vec(n, APP_TOLERANCE)
        self.steps = 0  # tony_app.steps: the reflex task's schedule counts them

    def decide(self, s: Sense, new_episode: B) -> tuple[Ints, Ints]:
        self.task.new_episode(new_episode)
        self.core.have_prev[new_episode] = False
        state, reward = self.task.observe(s.left, s.right, s.front, s.rear)
        if self.spec.id == REFLEX_ID:
            core = self.core
            reflex.schedule_step(self.steps, core.epsilon, core.alpha)
            a, _ = core.step(state, reward, active=(state & reflex.SCRIPTED) == 0)
            a = reflex.drive(state, a, s.front, s.rear, self.task.escape)
        else:
            a, _ = self.core.step(state, reward)
        self.task.act(a)
        self.steps += 1
        return a // 3, a % 3

    def table(self, i: int) -> bytes:
        return self.core.q[i].tobytes()


class CBrain:
    """The firmware's own tony_app, n of them, stepped through one C call."""

    def __init__(
        self, n: int, params: fp.Params, seeds: npt.ArrayLike, task: TaskSpec = TASKS["tony"]
    ) -> None:
        self.spec = task
        so = brick_lib()
        so.tb_app_size.restype = ctypes.c_uint
        self.so, self.n = so, n
        self.size = so.tb_app_size()
        self.apps = ctypes.create_string_buffer(self.size * n)
        seeds_arr = (ctypes.c_uint * n)(*[int(x) & 0xFFFFFFFF for x in np.broadcast_to(seeds, (n,))])
        rc = so.tb_init(
            self.apps,
            n,
            task.id,
            params.algo,
            params.rounding,
            params.alpha,
            params.gamma,
            params.epsilon,
            seeds_arr,
            APP_TOLERANCE,
        )
        if rc:
            raise fp.CoreError(rc, params.describe())
        self._out = np.zeros((2, n), dtype=np.uint8)

    def decide(self, s: Sense, new_episode: B) -> tuple[Ints, Ints]:
        ins = [
            np.ascontiguousarray(x, dtype=np.uint8) for x in (s.left, s.right, s.front, s.rear, new_episode)
        ]
        ptr = [x.ctypes.data_as(ctypes.c_void_p) for x in ins]
        out = self._out
        self.so.tb_step(
            self.apps,
            self.n,
            *ptr,
            out[0].ctypes.data_as(ctypes.c_void_p),
            out[1].ctypes.data_as(ctypes.c_void_p),
        )
        return out[0].astype(np.int64), out[1].astype(np.int64)

    def load(self, i: int, table: bytes, greedy: bool) -> None:
        """Table i becomes `table`; greedy: the brick's greedy mode."""
        if len(table) != self.spec.n_states * self.spec.n_actions:
            raise ValueError(f"{len(table)} bytes for a {self.spec.name} table")
        self.so.tb_load(self.apps, i, table, int(greedy))

    def table(self, i: int) -> bytes:
        buf = ctypes.create_string_buffer(self.spec.n_states * self.spec.n_actions)
        self.so.tb_table(self.apps, i, buf)
        return buf.raw


def as_tables(tables: npt.ArrayLike | bytes, task: TaskSpec) -> npt.NDArray[np.int8]:
    """Tables as int8 (count, states, actions); bytes are one table."""
    if isinstance(tables, bytes | bytearray):
        tables = np.frombuffer(bytes(tables), dtype=np.int8)
    arr = np.asarray(tables)
    if arr.dtype != np.int8:
        arr = np.array([np.frombuffer(bytes(t), dtype=np.int8) for t in tables])  # type: ignore[union-attr]
    cells = task.n_states * task.n_actions
    if arr.size % cells or arr.size == 0:
        raise ValueError(f"{arr.size} table bytes are no whole number of {task.name} tables ({cells} bytes)")
    return arr.reshape(-1, task.n_states, task.n_actions)


class GreedyBrain:
    """Fixed tables acting greedily, as the brick's greedy mode does: the
    lowest-index best action (qc_greedy), no exploring, no learning, no
    PRNG. Robots are table-major: table k drives robots k*starts ..
    k*starts + starts - 1."""

    def __init__(self, tables: npt.ArrayLike | bytes, starts: int, task: TaskSpec = TASKS["tony"]) -> None:
        q = as_tables(tables, task)
        self.q = np.repeat(q, starts, axis=0)
        self.n = len(self.q)
        self._idx = np.arange(self.n)
        self.task = task.vec(self.n, APP_TOLERANCE)
        self.reflex = task.id == REFLEX_ID

    def decide(self, s: Sense, new_episode: B) -> tuple[Ints, Ints]:
        self.task.new_episode(new_episode)
        state, _ = self.task.observe(s.left, s.right, s.front, s.rear)
        a = np.argmax(self.q[self._idx, state], axis=1).astype(np.int64)
        if self.reflex:
            a = reflex.drive(state, a, s.front, s.rear, self.task.escape)
        self.task.act(a)
        return a // 3, a % 3


class RandomBrain:
    def __init__(self, n: int, seed: int = 1) -> None:
        self.rng, self.n = np.random.default_rng(seed), n

    def decide(self, s: Sense, new_episode: B) -> tuple[Ints, Ints]:
        a = self.rng.integers(0, ACTIONS, self.n)
        return a // 3, a % 3


class BraitenbergBrain:
    """Crossed wiring: the brighter side's sensor drives the far motor, so
    the robot turns towards the light; it backs off what it bumps into."""

    def __init__(self, n: int, tolerance: int = APP_TOLERANCE) -> None:
        self.n, self.tol = n, tolerance

    def decide(self, s: Sense, new_episode: B) -> tuple[Ints, Ints]:
        d = s.left - s.right
        a = np.where(d < -self.tol, FWD, np.where(d > self.tol, STOP, FWD))
        c = np.where(d > self.tol, FWD, np.where(d < -self.tol, STOP, FWD))
        a = np.where(s.front != 0, BWD, np.where(s.rear != 0, FWD, a))
        c = np.where(s.front != 0, STOP, np.where(s.rear != 0, FWD, c))
        return a.astype(np.int64), c.astype(np.int64)


class HobbyistBrain:
    """What a careful hobbyist writes for this robot by hand: seek the light
    (ahead when both sensors agree, else a turn towards the brighter side on
    one wheel, never on the spot: a pivot stalls where the lamp makes the
    sides differ most) and, on a bump, a scripted escape: back off, then
    turn on the spot, each bump the other way, before seeking again; a rear
    bump drives on. No learning, no table: the bar a learner
    has to clear to be worth its RAM.

    Per robot it keeps the escape's phase and the side of the next turn;
    a new episode starts each robot afresh."""

    BACK_STEPS = 3  # 0.3 s backing off (tried 3-10 on the validation starts, seed 3000)
    TURN_STEPS = 6  # 0.6 s on the spot: about 140 degrees at 0.25 m/s wheels (tried 3-8)

    def __init__(self, n: int, tolerance: int = APP_TOLERANCE) -> None:
        self.n, self.tol = n, tolerance
        self.phase = np.zeros(n, dtype=np.int64)  # steps of escape left: back, then turn
        self.side = np.zeros(n, dtype=np.int64)  # 0: turn left next, 1: right

    def decide(self, s: Sense, new_episode: B) -> tuple[Ints, Ints]:
        self.phase[new_episode] = 0
        self.side[new_episode] = 0
        bumped = (s.front != 0) & (self.phase == 0)
        self.phase[bumped] = self.BACK_STEPS + self.TURN_STEPS
        self.side[bumped] ^= 1
        d = s.left - s.right
        # seeking: A is the left wheel, C the right; left brighter turns left
        a = np.where(d > self.tol, STOP, FWD)
        c = np.where(d < -self.tol, STOP, FWD)
        backing = self.phase > self.TURN_STEPS
        turning = (self.phase > 0) & ~backing
        left = self.side == 0
        a = np.where(backing, BWD, np.where(turning, np.where(left, BWD, FWD), a))
        c = np.where(backing, BWD, np.where(turning, np.where(left, FWD, BWD), c))
        a = np.where((s.rear != 0) & ~backing, FWD, a)
        c = np.where((s.rear != 0) & ~backing, FWD, c)
        self.phase = np.maximum(self.phase - 1, 0)
        return a.astype(np.int64), c.astype(np.int64)
