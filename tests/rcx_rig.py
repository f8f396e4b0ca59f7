"""An emulated RCX with the real keyed program on it: brickEmu built from its
source, brickOS booted, the keyed tonyq.lx downloaded with `dll`, started
with RUN, and the project's host on the tower's pty (tests/rcx, and
bench/rcx_bench.py)."""

from __future__ import annotations

import os
import secrets
import subprocess
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import can

from brickrl.paths import ROOT
from brickrl.protocol.client import BrickClient
from brickrl_sim.lightroom.room import load_room
from brickrl_sim.lightroom.world import World
from tests.rcx_emu import RcxEmu, build_brickemu, heap

BUILD = Path(os.environ.get("BRICKRL_BUILD", ROOT / "build"))
DLL_TRIES = 3
SENDER_STACK = 256  # port/rcx/link_rcx.h (tests/test_rcx_budget.py reads it from there)
# emu's sensor channels: input 1 (front touch + left light), input 3 (rear + right)
CH_LEFT, CH_RIGHT = 2, 0


def raw_for(light: int, touch: bool) -> int:
    """The 10-bit reading brickOS turns into this light (147 - raw / 7), or a pressed touch."""
    return 20 if touch else (147 - light) * 7 + 3


@dataclass
class Rig:
    rcx: RcxEmu
    lx: Path
    key: bytes
    download_s: float
    dll_tries: int = 0
    booted: list = field(default_factory=list)  # type: ignore[type-arg]
    loaded: list = field(default_factory=list)  # type: ignore[type-arg]
    bus: can.BusABC | None = None
    client: BrickClient | None = None
    feeding: threading.Event = field(default_factory=threading.Event)

    def brick_clock(self) -> tuple[int, int]:
        """(steps, brickOS's ms clock) read from one snapshot of the RCX's RAM:
        the step count (tony_app.steps) and sys_time at the same instant."""
        from brickrl.brick import brickos_memory as bm

        mem = self.rcx.memory()
        lx = bm.read_lx(self.lx)
        block = next(b for b in bm.walk(mem, bm.mm_start()) if b.size == lx.create + (lx.create & 1))
        app = _symbol(self.lx.with_suffix(".dc1"), "_app") - lx.base + block.at + bm.HEADER
        steps_at = app + APP_STEPS
        sys_time = _symbol_kernel("_sys_time")
        word = lambda at: int.from_bytes(mem[at : at + 4], "big")  # noqa: E731
        return word(steps_at), word(sys_time)

    def sense(self, left: int, right: int, front: bool = False, rear: bool = False) -> None:
        self.rcx.sensor(CH_LEFT, raw_for(left, front))
        self.rcx.sensor(CH_RIGHT, raw_for(right, rear))

    def connect(self, key: bytes | None = None) -> BrickClient:
        bus = can.Bus(interface="brickrl-lnp", channel=str(self.rcx.tower))
        # fd: the RCX program's frames are 64 bytes (a 61-byte chunk, not 5)
        return BrickClient(bus, node=1, fd=True, key=key, timeout=1.5, retries=4)

    def feed(self, seed: int = 7) -> threading.Thread:
        """The light room drives the sensors from the emulated motors, one
        step each 100 ms of the brick's clock (brickEmu runs in real time)."""
        world = World(load_room("default"), 1, seed)
        self.feeding.set()

        def run() -> None:
            while self.feeding.is_set():
                m = self.rcx.motors
                mode = {2: 0, 1: 1}  # brickOS fwd 2, rev 1; anything else stops
                world.step(mode.get(m[0].dir, 2), mode.get(m[2].dir, 2))
                s = world.sense()
                self.sense(int(s.left[0]), int(s.right[0]), bool(s.front[0]), bool(s.rear[0]))
                time.sleep(0.1)

        t = threading.Thread(target=run, daemon=True)
        t.start()
        return t


# tony_app.steps's offset on the H8/300 (qc_core 22 B, tony_task 5, the
# 216-cell table, then the word-aligned qu32): tests/rcx checks it by the
# steps a dump reports.
APP_STEPS = 244


def _symbol(dc1: Path, name: str) -> int:
    out = subprocess.run(["h8300-hms-nm", str(dc1)], capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[2] == name:
            return int(parts[0], 16)
    raise KeyError(f"{name} not in {dc1}")


def _symbol_kernel(name: str) -> int:
    """A kernel symbol's address (brickOS.lds gives them less 0x8000)."""
    import re

    from brickrl.brick import brickos_memory as bm

    m = re.search(rf"\b{name}\s*=\s*(0x[0-9a-fA-F]+)", (bm.BRICKOS / "brickOS.lds").read_text())
    if not m:
        raise KeyError(f"{name} not in brickOS.lds")
    return int(m.group(1), 16) + 0x8000


def build_keyed(key_file: Path) -> Path:
    out = BUILD / "keyed"
    subprocess.run(
        [
            "make",
            "-s",
            "-C",
            str(ROOT / "firmware"),
            f"{out}/rcx/tonyq.lx",
            f"BUILD={out}",
            f"RCX_KEY_FILE={key_file}",
        ],
        check=True,
        capture_output=True,
        text=True,
    )
    return out / "rcx" / "tonyq.lx"


@contextmanager
def started_rig(work: Path) -> Iterator[Rig]:
    work.mkdir(parents=True, exist_ok=True)
    key = secrets.token_bytes(16)
    (work / "test.key").write_text(key.hex() + "\n")
    lx = build_keyed(work / "test.key")
    emu = build_brickemu(BUILD / "brickemu")
    with RcxEmu(emu, work / "rig") as rcx:
        rcx.boot()
        r = Rig(rcx, lx, key, 0.0)
        r.booted = heap(rcx)
        r.sense(50, 50)
        said = []
        for _ in range(DLL_TRIES):  # as `brickrl flash` does: the IR drops a packet now and then
            t = time.monotonic()
            done = rcx.dll(lx)
            r.download_s = time.monotonic() - t
            r.dll_tries += 1
            if done.returncode == 0:
                break
            said.append((done.stdout + done.stderr).strip())
        else:
            raise RuntimeError(f"dll failed {DLL_TRIES} times: {said}")
        r.loaded = heap(rcx)
        rcx.press("R")
        r.client = r.connect(key)
        try:
            yield r
        finally:
            r.feeding.clear()
            r.client.close()
            r.client.bus.shutdown()
