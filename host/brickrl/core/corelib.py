"""ctypes binding of the C core built for the host (build/host/libqcore.so)."""

from __future__ import annotations

import ctypes
from functools import lru_cache

from brickrl.core import fixedpoint as fp
from brickrl.paths import host_binary

u8, s8 = ctypes.c_uint8, ctypes.c_int8


class CParams(ctypes.Structure):
    _fields_ = [
        ("algo", u8),
        ("rounding", u8),
        ("alpha", u8),
        ("gamma", u8),
        ("epsilon", u8),
        ("seed", ctypes.c_uint32),
    ]


class CTonySense(ctypes.Structure):
    _fields_ = [("light_left", u8), ("light_right", u8), ("front", u8), ("rear", u8)]


@lru_cache(maxsize=1)
def lib() -> ctypes.CDLL:
    so = ctypes.CDLL(str(host_binary("libqcore.so")))
    P = ctypes.POINTER
    sigs = {
        "qc_init": (ctypes.c_int, [ctypes.c_void_p, P(s8), u8, u8, P(CParams)]),
        "qc_set_params": (ctypes.c_int, [ctypes.c_void_p, P(CParams)]),
        "qc_clear_table": (None, [ctypes.c_void_p]),
        "qc_episode_start": (None, [ctypes.c_void_p]),
        "qc_greedy": (u8, [ctypes.c_void_p, u8]),
        "qc_select": (ctypes.c_int, [ctypes.c_void_p, u8, P(u8), P(u8)]),
        "qc_update": (ctypes.c_int, [ctypes.c_void_p, u8, u8, s8, u8, u8, u8]),
        "qc_step": (ctypes.c_int, [ctypes.c_void_p, u8, s8, u8, P(u8), P(u8)]),
        "qc_core_size": (ctypes.c_uint, []),
        "qc_params_size": (ctypes.c_uint, []),
        "tony_task_size": (ctypes.c_uint, []),
        "tony_init": (None, [ctypes.c_void_p, u8]),
        "tony_observe": (u8, [ctypes.c_void_p, P(CTonySense), P(s8)]),
        "seek_observe": (u8, [ctypes.c_void_p, P(CTonySense), P(s8)]),
        "tony_task_observe": (u8, [ctypes.c_void_p, P(CTonySense), P(s8), u8]),
        "tony_act": (None, [ctypes.c_void_p, u8]),
        "tony_motors": (None, [u8, P(u8), P(u8)]),
        "rcx_light_pct": (u8, [ctypes.c_uint16]),
        "rcx_touch_closed": (u8, [ctypes.c_uint16]),
        "crc16_update": (ctypes.c_uint16, [ctypes.c_uint16, ctypes.c_char_p, ctypes.c_uint16]),
    }
    for name, (res, args) in sigs.items():
        fn = getattr(so, name)
        fn.restype, fn.argtypes = res, args
    if so.qc_params_size() != ctypes.sizeof(CParams):
        raise RuntimeError("qc_params layout differs between C and corelib.py")
    return so


def _c_params(p: fp.Params) -> CParams:
    return CParams(p.algo, p.rounding, p.alpha, p.gamma, p.epsilon, p.seed)


class CCore:
    """The C core with the mirror's interface; errors raise CoreError."""

    def __init__(self, n_states: int, n_actions: int, params: fp.Params) -> None:
        self._lib = lib()
        self._core = ctypes.create_string_buffer(self._lib.qc_core_size())
        self.n_states, self.n_actions = n_states, n_actions
        self._table = (s8 * max(1, n_states * n_actions))()
        if not (0 <= n_states <= 255 and 0 <= n_actions <= 255):
            raise fp.CoreError(fp.E_SHAPE, f"shape {n_states}x{n_actions}")
        rc = self._lib.qc_init(self._core, self._table, n_states, n_actions, _c_params(params))
        self._check(rc, "init")
        self._lib.qc_clear_table(self._core)
        self._a, self._e = u8(), u8()

    @staticmethod
    def _byte(v: int, code: int, what: str) -> int:
        # ctypes would silently wrap 300 to 44, a valid index: refuse first.
        if not 0 <= v <= 255:
            raise fp.CoreError(code, f"{what} {v}")
        return v

    @staticmethod
    def _check(rc: int, what: str) -> None:
        if rc:
            raise fp.CoreError(rc, what)

    def set_params(self, params: fp.Params) -> None:
        self._check(self._lib.qc_set_params(self._core, _c_params(params)), "set_params")

    def table_bytes(self) -> bytes:
        return ctypes.string_at(self._table, self.n_states * self.n_actions)

    def load_table(self, data: bytes) -> None:
        n = self.n_states * self.n_actions
        if len(data) != n:
            raise fp.CoreError(fp.E_SHAPE, f"table of {len(data)} bytes for {n} cells")
        ctypes.memmove(self._table, data, n)

    def episode_start(self) -> None:
        self._lib.qc_episode_start(self._core)

    def greedy(self, s: int) -> int:
        if not 0 <= s < self.n_states:
            raise fp.CoreError(fp.E_STATE, f"state {s}")
        return int(self._lib.qc_greedy(self._core, s))

    def select(self, s: int) -> tuple[int, bool]:
        s = self._byte(s, fp.E_STATE, "state")
        self._check(self._lib.qc_select(self._core, s, self._a, self._e), f"select state {s}")
        return self._a.value, bool(self._e.value)

    def update(self, s: int, a: int, r: int, s2: int, a2: int = 0, terminal: bool = False) -> None:
        s, s2 = self._byte(s, fp.E_STATE, "state"), self._byte(s2, fp.E_STATE, "state")
        a, a2 = self._byte(a, fp.E_ACTION, "action"), self._byte(a2, fp.E_ACTION, "action")
        if not fp.Q_MIN <= r <= fp.Q_MAX:
            raise fp.CoreError(fp.E_PARAM, f"reward {r} outside int8")
        self._check(self._lib.qc_update(self._core, s, a, r, s2, a2, terminal), f"update {s},{a}")

    def step(self, s: int, r: int, terminal: bool = False) -> tuple[int, bool] | None:
        s = self._byte(s, fp.E_STATE, "state")
        if not fp.Q_MIN <= r <= fp.Q_MAX:
            raise fp.CoreError(fp.E_PARAM, f"reward {r} outside int8")
        self._check(self._lib.qc_step(self._core, s, r, terminal, self._a, self._e), f"step state {s}")
        return None if terminal else (self._a.value, bool(self._e.value))
