"""ctypes binding of the trace learners (firmware/core/qtrace.c, qvalue.c)
in the host's shared library (build/host/libqcore.so), with the mirror's
interface (host/brickrl/core/mirror_trace.py)."""

from __future__ import annotations

import ctypes
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from brickrl.core import fixedpoint as fp
from brickrl.core.corelib import lib as core_lib
from brickrl.core.mirror_trace import TraceParams, ValueParams

u8, s8, u16, s16 = ctypes.c_uint8, ctypes.c_int8, ctypes.c_uint16, ctypes.c_int16


class CTraceParams(ctypes.Structure):
    _fields_ = [
        ("algo", u8),
        ("rounding", u8),
        ("alpha", u8),
        ("gamma", u8),
        ("epsilon", u8),
        ("lam", u8),
        ("kind", u8),
        ("shift", s8),
        ("seed", ctypes.c_uint32),
    ]


class CValueParams(ctypes.Structure):
    _fields_ = [
        ("algo", u8),
        ("rounding", u8),
        ("alpha", u8),
        ("gamma", u8),
        ("lam", u8),
        ("kind", u8),
        ("shift", s8),
        ("seed", ctypes.c_uint32),
    ]


@lru_cache(maxsize=1)
def lib() -> ctypes.CDLL:
    so = core_lib()
    P, vp = ctypes.POINTER, ctypes.c_void_p
    sigs = {
        "qt_init": (ctypes.c_int, [vp, P(s8), P(u8), P(u16), u16, u16, u8, P(CTraceParams)]),
        "qt_set_params": (ctypes.c_int, [vp, P(CTraceParams)]),
        "qt_clear_table": (None, [vp]),
        "qt_episode_start": (None, [vp]),
        "qt_greedy": (u8, [vp, u16]),
        "qt_select": (ctypes.c_int, [vp, u16, P(u8), P(u8)]),
        "qt_step": (ctypes.c_int, [vp, u16, s16, u8, P(u8), P(u8)]),
        "qv_init": (
            ctypes.c_int,
            [vp, P(s8), P(u8), P(u16), u16, P(u16), P(s16), u16, u16, P(CValueParams)],
        ),
        "qv_set_params": (ctypes.c_int, [vp, P(CValueParams)]),
        "qv_fill": (None, [vp, s8]),
        "qv_episode_start": (None, [vp]),
        "qv_step": (ctypes.c_int, [vp, u16, s16, u8]),
        "qv_random_walk": (
            ctypes.c_int,
            [P(CValueParams), u16, s8, s16, s16, u16, ctypes.c_uint32, P(s8)],
        ),
        "qt_core_size": (ctypes.c_uint, []),
        "qt_params_size": (ctypes.c_uint, []),
        "qv_core_size": (ctypes.c_uint, []),
        "qv_params_size": (ctypes.c_uint, []),
    }
    for name, (res, args) in sigs.items():
        fn = getattr(so, name)
        fn.restype, fn.argtypes = res, args
    if so.qt_params_size() != ctypes.sizeof(CTraceParams) or so.qv_params_size() != ctypes.sizeof(
        CValueParams
    ):
        raise RuntimeError("qt_params/qv_params layout differs between C and tracelib.py")
    return so


def _tp(p: TraceParams) -> CTraceParams:
    return CTraceParams(p.algo, p.rounding, p.alpha, p.gamma, p.epsilon, p.lam, p.kind, p.shift, p.seed)


def _vp(p: ValueParams) -> CValueParams:
    return CValueParams(p.algo, p.rounding, p.alpha, p.gamma, p.lam, p.kind, p.shift, p.seed)


def _check(rc: int, what: str) -> None:
    if rc:
        raise fp.CoreError(rc, what)


class CTraceCore:
    """qt_core in C: SARSA(lambda) / Watkins's Q(lambda)."""

    def __init__(self, n_states: int, n_actions: int, cap: int, params: TraceParams) -> None:
        if not (1 <= n_states <= 0xFFFF and 1 <= n_actions <= 255 and n_states * n_actions <= 0xFFFF):
            raise fp.CoreError(fp.E_SHAPE, f"shape {n_states}x{n_actions}")
        if not 1 <= cap <= 0xFFFF:
            raise fp.CoreError(fp.E_SHAPE, f"trace list of {cap}")
        self._lib = lib()
        self.n_states, self.n_actions = n_states, n_actions
        n = n_states * n_actions
        self._core = ctypes.create_string_buffer(self._lib.qt_core_size())
        self._q = (s8 * n)()
        self._tr = (u8 * n)()
        self._act = (u16 * cap)()
        lb = self._lib
        rc = lb.qt_init(self._core, self._q, self._tr, self._act, cap, n_states, n_actions, _tp(params))
        _check(rc, "qt_init")
        self._lib.qt_clear_table(self._core)
        self._a, self._e = u8(), u8()

    def set_params(self, params: TraceParams) -> None:
        _check(self._lib.qt_set_params(self._core, _tp(params)), "qt_set_params")

    def table_bytes(self) -> bytes:
        return ctypes.string_at(self._q, len(self._q))

    def trace_bytes(self) -> bytes:
        return ctypes.string_at(self._tr, len(self._tr))

    def table(self) -> npt.NDArray[np.int8]:
        return np.frombuffer(self.table_bytes(), dtype=np.int8).reshape(self.n_states, self.n_actions)

    def load_table(self, data: bytes) -> None:
        if len(data) != len(self._q):
            raise fp.CoreError(fp.E_SHAPE, f"table of {len(data)} bytes")
        ctypes.memmove(self._q, data, len(data))

    def episode_start(self) -> None:
        self._lib.qt_episode_start(self._core)

    def greedy(self, s: int) -> int:
        if not 0 <= s < self.n_states:
            raise fp.CoreError(fp.E_STATE, f"state {s}")
        return int(self._lib.qt_greedy(self._core, s))

    def step(self, s: int, r: int, terminal: bool = False) -> tuple[int, bool] | None:
        if not 0 <= s <= 0xFFFF:
            raise fp.CoreError(fp.E_STATE, f"state {s}")
        if not -32768 <= r <= 32767:
            raise fp.CoreError(fp.E_PARAM, f"reward {r} outside int16")
        _check(self._lib.qt_step(self._core, s, r, terminal, self._a, self._e), f"qt_step {s}")
        return None if terminal else (self._a.value, bool(self._e.value))


class CValueCore:
    """qv_core in C: TD(0), Monte Carlo, TD(lambda)."""

    def __init__(self, n_states: int, params: ValueParams, cap: int = 0, ep_cap: int = 0) -> None:
        if not 1 <= n_states <= 0xFFFF:
            raise fp.CoreError(fp.E_SHAPE, f"{n_states} states")
        self._lib = lib()
        self.n_states = n_states
        self._core = ctypes.create_string_buffer(self._lib.qv_core_size())
        self._v = (s8 * n_states)()
        self._tr = (u8 * n_states)() if cap else None
        self._act = (u16 * cap)() if cap else None
        self._es = (u16 * ep_cap)() if ep_cap else None
        self._er = (s16 * ep_cap)() if ep_cap else None
        _check(
            self._lib.qv_init(
                self._core,
                self._v,
                self._tr,
                self._act,
                cap,
                self._es,
                self._er,
                ep_cap,
                n_states,
                _vp(params),
            ),
            "qv_init",
        )
        self._lib.qv_fill(self._core, 0)

    def set_params(self, params: ValueParams) -> None:
        _check(self._lib.qv_set_params(self._core, _vp(params)), "qv_set_params")

    def fill(self, value: int) -> None:
        self._lib.qv_fill(self._core, value)

    def table_bytes(self) -> bytes:
        return ctypes.string_at(self._v, self.n_states)

    def trace_bytes(self) -> bytes:
        return ctypes.string_at(self._tr, self.n_states) if self._tr is not None else bytes(self.n_states)

    def episode_start(self) -> None:
        self._lib.qv_episode_start(self._core)

    def step(self, s: int, r: int, terminal: bool = False) -> None:
        if not 0 <= s <= 0xFFFF:
            raise fp.CoreError(fp.E_STATE, f"state {s}")
        if not -32768 <= r <= 32767:
            raise fp.CoreError(fp.E_PARAM, f"reward {r} outside int16")
        _check(self._lib.qv_step(self._core, s, r, terminal), f"qv_step {s}")


def random_walk(
    params: ValueParams, n: int, v0: int, r_left: int, r_right: int, episodes: int, env_seed: int
) -> npt.NDArray[np.int8]:
    """The int8 values after each episode of the n-state walk (episodes x n), run in C."""
    out = (s8 * (episodes * n))()
    _check(lib().qv_random_walk(_vp(params), n, v0, r_left, r_right, episodes, env_seed, out), "random walk")
    return np.frombuffer(bytes(out), dtype=np.int8).reshape(episodes, n)
