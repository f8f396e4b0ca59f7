"""Trace vector scripts: the same text drives firmware/tools/tracerun.c (on
the host or under qemu-arm) and the mirror (mirror_trace.py); outputs are
diffed. Commands are listed in tracerun.c and firmware/SPEC.md."""

from __future__ import annotations

import binascii
import random

from brickrl.core import fixedpoint as fp
from brickrl.core.mirror_trace import (
    E_FULL,
    LAMBDA_ONE,
    SHIFT_MAX,
    SHIFT_MIN,
    Rng,
    TraceCore,
    TraceParams,
    Traces,
    ValueCore,
    ValueParams,
)

MAX_CELLS = 4096
MAX_ACTIVE = 256
MAX_EPISODE = 512


def _dump(name: str, t: Traces, value_bytes: bytes) -> str:
    crc = binascii.crc_hqx(value_bytes, 0xFFFF)
    lst = "".join(f"{c:04x}" for c in t.active) or "-"
    return f"{name} {crc:04x} {len(t.active)} {lst} {value_bytes.hex()} {bytes(t.trace).hex()}"


class MirrorTraceRunner:
    def __init__(self) -> None:
        self.t: TraceCore | None = None
        self.v: ValueCore | None = None

    def command(self, line: str) -> str | None:
        words = line.split()
        if not words or words[0].startswith("#"):
            return None
        name = words[0]
        a = [int(w, 0) for w in words[1:]]
        if name == "tinit":
            ns, na, cap = a[0], a[1], a[2]
            if ns < 1 or na < 1 or na > 255 or ns * na > MAX_CELLS or cap < 1 or cap > MAX_ACTIVE:
                return f"tinit {fp.E_SHAPE}"
            try:
                self.t = TraceCore(ns, na, cap, TraceParams(*a[3:12]))
            except fp.CoreError as e:
                return f"tinit {e.code}"
            return "tinit 0"
        if name == "tparams":
            if self.t is None:
                return f"tparams {fp.E_NULL}"
            try:
                self.t.set_params(TraceParams(*a[:9]))
            except fp.CoreError as e:
                return f"tparams {e.code}"
            return "tparams 0"
        if name == "tfill":
            if self.t is not None:
                self.t.t.value[:] = [a[0]] * len(self.t.t.value)
            return "tfill"
        if name == "tstep":
            if self.t is None:
                return f"tstep {fp.E_NULL} - -"
            try:
                out = self.t.step(a[0], a[1], bool(a[2]))
            except fp.CoreError as e:
                return f"tstep {e.code} - -"
            return "tstep 0 - -" if out is None else f"tstep 0 {out[0]} {int(out[1])}"
        if name == "tepisode":
            if self.t is not None:
                self.t.episode_start()
            return "tepisode"
        if name == "tgreedy":
            if self.t is None or not 0 <= a[0] < self.t.n_states:
                return f"tgreedy {fp.E_STATE}"
            return f"tgreedy 0 {self.t.greedy(a[0])}"
        if name == "tdump":
            return "tdump -" if self.t is None else _dump("tdump", self.t.t, self.t.table_bytes())
        if name == "vinit":
            ns, cap, epcap = a[0], a[1], a[2]
            if ns < 1 or ns > MAX_CELLS or not 0 <= cap <= MAX_ACTIVE or not 0 <= epcap <= MAX_EPISODE:
                return f"vinit {fp.E_SHAPE}"
            try:
                self.v = ValueCore(ns, ValueParams(*a[3:11]), cap, epcap)
            except fp.CoreError as e:
                return f"vinit {e.code}"
            return "vinit 0"
        if name == "vparams":
            if self.v is None:
                return f"vparams {fp.E_NULL}"
            try:
                self.v.set_params(ValueParams(*a[:8]))
            except fp.CoreError as e:
                return f"vparams {e.code}"
            return "vparams 0"
        if name == "vfill":
            if self.v is not None:
                self.v.fill(a[0])
            return "vfill"
        if name == "vstep":
            if self.v is None:
                return f"vstep {fp.E_NULL}"
            try:
                self.v.step(a[0], a[1], bool(a[2]))
            except fp.CoreError as e:
                return f"vstep {e.code}"
            return "vstep 0"
        if name == "vepisode":
            if self.v is not None:
                self.v.episode_start()
            return "vepisode"
        if name == "vdump":
            return "vdump -" if self.v is None else _dump("vdump", self.v.t, self.v.table_bytes())
        return f"error unknown-command {name}"


def run_trace_mirror(script: str) -> str:
    runner = MirrorTraceRunner()
    out = (runner.command(line) for line in script.splitlines())
    return "".join(o + "\n" for o in out if o is not None)


def _byte(rng: random.Random, edge: bool) -> int:
    return rng.choice([0, 1, 2, 127, 128, 254, 255]) if edge else rng.randint(0, 255)


def random_trace_script(rng: random.Random, transitions: int, *, edge: bool = False) -> tuple[str, int]:
    """A session of one control learner and one value learner: random
    parameters, transitions and episode ends, with dumps. Returns the script
    and the number of step commands in it. edge=True leans on the corners:
    saturated tables, extreme bytes and rewards, tiny trace lists, invalid
    indices and parameters."""
    lines: list[str] = []
    steps = 0

    def tparams() -> str:
        algo = rng.choice([0, 1, 1, 2]) if edge else rng.randint(0, 1)
        rounding = rng.choice([0, 1, 1, 2, 3]) if edge else rng.choice([0, 1, 1, 2])
        gamma = rng.choice([0, 64, 127, 128, 129]) if edge else rng.randint(64, 128)
        lam = rng.choice([0, 64, 115, 127, 128, 129]) if edge else rng.randint(0, LAMBDA_ONE)
        shifts = [SHIFT_MIN - 1, SHIFT_MIN, -3, 0, 6, SHIFT_MAX, SHIFT_MAX + 1]
        shift = rng.choice(shifts) if edge else rng.randint(-4, 4)
        return (
            f"{algo} {rounding} {_byte(rng, edge)} {gamma} {_byte(rng, edge) // (1 if edge else 4)} {lam} "
            f"{rng.randint(0, 2) if edge else rng.randint(0, 1)} {shift} {rng.randint(0, 2**32 - 1)}"
        )

    def vparams() -> str:
        algo = rng.choice([0, 1, 2, 3]) if edge else rng.randint(0, 2)
        rounding = rng.choice([0, 1, 2, 3]) if edge else rng.choice([0, 1, 1, 2])
        gamma = rng.choice([0, 127, 128, 129]) if edge else rng.randint(64, 128)
        lam = rng.choice([0, 115, 128, 129]) if edge else rng.randint(0, LAMBDA_ONE)
        shift = rng.choice([-8, -7, 0, 6, 7, 8]) if edge else rng.randint(-3, 6)
        return (
            f"{algo} {rounding} {_byte(rng, edge)} {gamma} {lam} {rng.randint(0, 1)} {shift} "
            f"{rng.randint(0, 2**32 - 1)}"
        )

    ns = rng.choice([1, 2, 300, 342]) if edge else rng.randint(1, 400)
    na = rng.randint(1, min(10, MAX_CELLS // ns))
    cap = rng.choice([1, 2, 3, 256]) if edge else rng.randint(1, 48)
    lines.append(f"tinit {ns} {na} {cap} {tparams()}")
    vns = rng.choice([1, 2, 300]) if edge else rng.randint(1, 60)
    lines.append(f"vinit {vns} {rng.randint(0, 40)} {rng.choice([0, 1, 8, 64, 512])} {vparams()}")
    if edge:
        lines.append(f"tfill {rng.choice([-128, -127, 0, 126, 127])}")
        lines.append(f"vfill {rng.choice([-128, 0, 127])}")

    def reward() -> int:
        if edge:
            return rng.choice([-32768, -1000, -500, -128, -1, 0, 1, 127, 1000, 32767])
        return rng.choice([rng.randint(-3, 3), rng.randint(-128, 127), rng.randint(-1000, 1000)])

    # a few hot states, so traces meet cells they already mark
    hot = [rng.randint(0, ns - 1) for _ in range(rng.randint(1, 12))]
    vhot = [rng.randint(0, vns - 1) for _ in range(rng.randint(1, 8))]
    while steps < transitions:
        k = rng.random()
        if k < 0.5:
            s = rng.choice(hot) if rng.random() < 0.8 else rng.randint(0, ns + (2 if edge else 0))
            lines.append(f"tstep {s} {reward()} {int(rng.random() < 0.04)}")
            steps += 1
        elif k < 0.9:
            s = rng.choice(vhot) if rng.random() < 0.8 else rng.randint(0, vns + (2 if edge else 0))
            lines.append(f"vstep {s} {reward()} {int(rng.random() < 0.06)}")
            steps += 1
        elif k < 0.92:
            lines.append("tepisode" if rng.random() < 0.5 else "vepisode")
        elif k < 0.935:
            lines.append(f"tparams {tparams()}" if rng.random() < 0.5 else f"vparams {vparams()}")
        elif k < 0.95:
            lines.append(f"tgreedy {rng.randint(0, ns)}")
        elif k < 0.96:
            lines.append("tdump" if rng.random() < 0.5 else "vdump")
    lines += ["tdump", "vdump"]
    return "\n".join(lines) + "\n", steps


def random_walk_mirror(
    params: ValueParams, n: int, v0: int, r_left: int, r_right: int, episodes: int, env_seed: int
) -> list[list[int]]:
    """The mirror's run of trace_shim.c's qv_random_walk: the values after each episode."""
    core = ValueCore(n + 1, params, cap=n + 1, ep_cap=16384)
    core.fill(v0)
    core.t.value[n] = 0
    env = Rng(env_seed)
    out = []
    for _ in range(episodes):
        s = n // 2
        core.episode_start()
        core.step(s, 0)
        while True:
            if env.draw() >> 31:
                if s + 1 == n:
                    core.step(n, r_right, True)
                    break
                s += 1
            else:
                if s == 0:
                    core.step(n, r_left, True)
                    break
                s -= 1
            core.step(s, 0)
        out.append(list(core.t.value[:n]))
    return out


__all__ = [
    "E_FULL",
    "MirrorTraceRunner",
    "random_trace_script",
    "random_walk_mirror",
    "run_trace_mirror",
]
