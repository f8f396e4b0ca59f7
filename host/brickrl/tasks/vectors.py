"""Vector scripts: the same text drives the C core (firmware/tools/vecrun.c,
on the host or under qemu-arm) and the mirror; outputs are diffed.

Commands, one per line (firmware/SPEC.md lists them with their replies):
init NS NA ALGO ROUNDING ALPHA GAMMA EPS SEED | params ALGO ROUNDING ALPHA
GAMMA EPS SEED | table HEX | step S R T | select S | update S A R S2 A2 T |
episode | greedy S | dump | tony TOL | seek TOL | reflex TOL | observe L R F B | act A
"""

from __future__ import annotations

import binascii
import random
import subprocess
from pathlib import Path

from brickrl.core import fixedpoint as fp
from brickrl.core.mirror import QCore
from brickrl.tasks.reflex import ReflexTask
from brickrl.tasks.seek import SeekTask
from brickrl.tasks.tony import Sense, TonyTask, motors


def _params(v: list[int]) -> fp.Params:
    return fp.Params(*v[:6])


class MirrorRunner:
    def __init__(self) -> None:
        self.core: QCore | None = None
        self.task: TonyTask | SeekTask | ReflexTask = TonyTask()

    def _rc(self, fn) -> int:  # type: ignore[no-untyped-def]
        try:
            fn()
        except fp.CoreError as e:
            return e.code
        return fp.OK

    def command(self, line: str) -> str | None:
        words = line.split()
        if not words or words[0].startswith("#"):
            return None
        name, args = words[0], words[1:]
        if name != "table":
            v = [int(w, 0) for w in args]
        core = self.core
        if name == "init":
            ns, na = v[0], v[1]
            try:
                if ns < 0 or na < 0 or ns * na > 4096:
                    raise fp.CoreError(fp.E_SHAPE)
                self.core = QCore(ns, na, _params(v[2:]))
            except fp.CoreError as e:
                return f"init {e.code}"
            return "init 0"
        if name == "params":
            p = _params(v)
            if core is None:
                return f"params {p.check()}"
            return f"params {self._rc(lambda: core.set_params(p))}"
        if name == "dump":
            if core is None:
                return "dump 0 0 ffff "
            data = core.table_bytes()
            return f"dump {core.n_states} {core.n_actions} {binascii.crc_hqx(data, 0xFFFF):04x} {data.hex()}"
        if name == "table":
            if core is None:
                return "table 0"
            hexed = args[0] if args else ""
            n = core.n_states * core.n_actions
            try:
                data = bytes.fromhex(hexed[: 2 * n])
            except ValueError:
                return f"table {fp.E_SHAPE}"
            if len(data) != n:
                return f"table {fp.E_SHAPE}"
            core.load_table(data)
            return "table 0"
        if name == "episode":
            if core is not None:
                core.episode_start()
            return "episode"
        if name in ("tony", "seek", "reflex"):
            self.task = {"tony": TonyTask, "seek": SeekTask, "reflex": ReflexTask}[name](v[0])
            return name
        if name == "observe":
            s, r = self.task.observe(Sense(v[0], v[1], bool(v[2]), bool(v[3])))
            return f"observe {s} {r}"
        if name == "act":
            self.task.act(v[0])
            ma, mc = motors(v[0])
            return f"act {ma} {mc}"
        if core is None:
            return f"{name} {fp.E_STATE}" + (" - -" if name in ("step", "select") else "")
        if name == "greedy":
            if not 0 <= v[0] < core.n_states:
                return f"greedy {fp.E_STATE}"
            return f"greedy 0 {core.greedy(v[0])}"
        if name in ("step", "select"):
            try:
                out = core.step(v[0], v[1], bool(v[2])) if name == "step" else core.select(v[0])
            except fp.CoreError as e:
                return f"{name} {e.code} - -"
            return f"{name} 0 - -" if out is None else f"{name} 0 {out[0]} {int(out[1])}"
        if name == "update":
            return f"update {self._rc(lambda: core.update(v[0], v[1], v[2], v[3], v[4], bool(v[5])))}"
        return f"error unknown-command {name}"


def run_mirror(script: str) -> str:
    runner = MirrorRunner()
    out = (runner.command(line) for line in script.splitlines())
    return "".join(o + "\n" for o in out if o is not None)


def run_binary(cmd: list[str | Path], script: str, timeout: float = 600) -> str:
    res = subprocess.run(
        [str(c) for c in cmd], input=script, capture_output=True, text=True, timeout=timeout, check=False
    )
    if res.returncode != 0:
        raise RuntimeError(f"{cmd[0]} exited {res.returncode}: {res.stderr[-2000:]}")
    return res.stdout


def random_script(rng: random.Random, transitions: int, *, edge: bool = False) -> str:
    """A session of random parameters and transitions, with a dump at the end.

    edge=True leans on the corners: saturating rewards, extreme bytes,
    invalid indices and parameters, all-equal rows.
    """
    ns, na = rng.randint(1, 30), rng.randint(1, 12)

    def byte() -> int:
        return rng.choice((0, 1, 127, 128, 254, 255, rng.randint(0, 255))) if edge else rng.randint(0, 255)

    algo, rounding = rng.randrange(3), rng.randrange(3)
    gamma = rng.choice((0, 64, 127, 128, rng.randint(0, 128)))
    lines = [f"init {ns} {na} {algo} {rounding} {byte()} {gamma} {byte()} {rng.getrandbits(32)}"]
    if edge and rng.random() < 0.5:
        fill = rng.choice((-128, 127, 0, rng.randint(-128, 127)))
        lines.append("table " + bytes([fill & 0xFF] * (ns * na)).hex())
    for _ in range(transitions):
        k = rng.random()
        s = rng.randrange(ns + (3 if edge else 0))
        r = rng.choice((-128, 127, -1, 1, 0, rng.randint(-128, 127))) if edge else rng.randint(-20, 20)
        if k < 0.80:
            lines.append(f"step {s} {r} {int(rng.random() < 0.05)}")
        elif k < 0.87:
            a, a2 = rng.randrange(na + (2 if edge else 0)), rng.randrange(na)
            lines.append(f"update {s} {a} {r} {rng.randrange(ns)} {a2} {int(rng.random() < 0.2)}")
        elif k < 0.92:
            lines.append(f"select {s}")
        elif k < 0.95:
            lines.append("episode")
        elif k < 0.97:
            lines.append(f"greedy {s}")
        elif k < 0.99 and edge:
            lines.append(
                f"params {rng.randrange(5)} {rng.randrange(4)} {byte()} "
                f"{rng.choice((128, 129, 255, rng.randint(0, 128)))} {byte()} {rng.getrandbits(32)}"
            )
        else:
            lines.append("dump")
    lines.append("dump")
    return "\n".join(lines) + "\n"
