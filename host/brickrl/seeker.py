"""The light seeker's brains, each deciding motor modes from the sensors
of many robots at once: the mirror (VecQCore + the task), the real C apps
in-process (libbrick.so's tony_batch), and the two baselines."""

from __future__ import annotations

import ctypes

import numpy as np
import numpy.typing as npt

from lightroom.world import Sense

from . import fixedpoint as fp
from .mirror_vec import VecQCore
from .protocol.cbrick import lib as brick_lib
from .tony import ACTIONS, BWD, FWD, STATES, STOP
from .tony_vec import VecTonyTask
from .trace import APP_TOLERANCE

B = npt.NDArray[np.bool_]
Ints = npt.NDArray[np.int64]


class MirrorBrain:
    """The Python mirror of the brick: bit-exact with the C app."""

    def __init__(self, n: int, params: fp.Params, seeds: npt.ArrayLike) -> None:
        self.core = VecQCore(
            n,
            STATES,
            ACTIONS,
            params.algo,
            params.rounding,
            params.alpha,
            params.gamma,
            params.epsilon,
            seeds,
        )
        self.task = VecTonyTask(n, APP_TOLERANCE)

    def decide(self, s: Sense, new_episode: B) -> tuple[Ints, Ints]:
        self.task.new_episode(new_episode)
        self.core.have_prev[new_episode] = False
        state, reward = self.task.observe(s.left, s.right, s.front, s.rear)
        a, _ = self.core.step(state, reward)
        self.task.act(a)
        return a // 3, a % 3

    def table(self, i: int) -> bytes:
        return self.core.q[i].tobytes()


class CBrain:
    """The firmware's own tony_app, n of them, stepped through one C call."""

    def __init__(self, n: int, params: fp.Params, seeds: npt.ArrayLike) -> None:
        so = brick_lib()
        so.tb_app_size.restype = ctypes.c_uint
        self.so, self.n = so, n
        self.size = so.tb_app_size()
        self.apps = ctypes.create_string_buffer(self.size * n)
        seeds_arr = (ctypes.c_uint * n)(*[int(x) & 0xFFFFFFFF for x in np.broadcast_to(seeds, (n,))])
        rc = so.tb_init(
            self.apps,
            n,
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

    def table(self, i: int) -> bytes:
        buf = ctypes.create_string_buffer(STATES * ACTIONS)
        self.so.tb_table(self.apps, i, buf)
        return buf.raw


class GreedyBrain(MirrorBrain):
    """A fixed table acting greedily (epsilon 0, alpha 0: it learns nothing)."""

    def __init__(self, n: int, table: bytes, seed: int = 1) -> None:
        super().__init__(
            n, fp.Params(fp.QLEARN, fp.ROUND_FLOOR, 0, fp.GAMMA_ONE, 0, seed), np.arange(n) + seed
        )
        self.core.q[:] = np.frombuffer(table, dtype=np.int8).reshape(STATES, ACTIONS)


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
