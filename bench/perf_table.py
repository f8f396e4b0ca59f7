"""Instruction counts (callgrind), mirror throughput and target sizes."""

from __future__ import annotations

import random
import re
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from brickrl.core import fixedpoint as fp
from brickrl.core.corelib import CCore
from brickrl.core.mirror import QCore
from brickrl.core.mirror_vec import VecQCore
from brickrl.paths import ARM_BUILD, RCX_BUILD, host_binary


def callgrind_total(args: list[str]) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "cg.out"
        res = subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", *args],
            capture_output=True,
            text=True,
            check=True,
        )
        m = re.search(r"Collected : (\d+)", res.stderr)
        if not m:
            raise RuntimeError("callgrind printed no total")
        return int(m.group(1))


def instructions_per_step() -> list[list[str]]:
    exe = str(host_binary("bench_core"))
    n = 200_000
    rows = []
    for algo, rnd in [
        (fp.QLEARN, fp.ROUND_STOCHASTIC),
        (fp.QLEARN, fp.ROUND_FLOOR),
        (fp.SARSA, fp.ROUND_STOCHASTIC),
        (fp.SEED, fp.ROUND_STOCHASTIC),
    ]:
        base = callgrind_total([exe, "0", str(algo), str(rnd)])
        full = callgrind_total([exe, str(n), str(algo), str(rnd)])
        # The loop also draws one environment number a step (xorshift, ~10 instr).
        rows.append([f"{fp.ALGO_NAMES[algo]} / {fp.ROUND_NAMES[rnd]}", f"{(full - base) / n:.0f}"])
    return rows


def _rate(fn, steps: int) -> float:  # type: ignore[no-untyped-def]
    t0 = time.perf_counter()
    fn()
    return steps / (time.perf_counter() - t0)


def throughput() -> list[list[str]]:
    rng = random.Random(3)
    trans = [(rng.randrange(24), rng.randint(-5, 5)) for _ in range(100_000)]
    rows = []

    def loop(core) -> None:  # type: ignore[no-untyped-def]
        for s, r in trans:
            core.step(s, r)

    p = fp.Params()
    for label, cls in [("pure-Python mirror (QCore.step)", QCore), ("C core via ctypes (CCore.step)", CCore)]:
        rows.append([label, "1", f"{_rate(lambda cls=cls: loop(cls(24, 9, p)), len(trans)):,.0f}"])
    for b, n in [(100, 2000), (10_000, 300), (100_000, 40)]:
        v = VecQCore(b, 24, 9, seed=np.arange(b) + 1)
        gen = np.random.default_rng(1)
        s = gen.integers(0, 24, (n, b))
        r = gen.integers(-5, 6, (n, b))

        def run(v=v, s=s, r=r, n=n) -> None:  # type: ignore[no-untyped-def]
            for i in range(n):
                v.step(s[i], r[i])

        rows.append(["vectorised mirror (VecQCore.step)", f"{b:,}", f"{_rate(run, n * b):,.0f}"])
    return rows


def _size(tool: str, obj: Path) -> tuple[int, int, int]:
    out = subprocess.run([tool, str(obj)], capture_output=True, text=True, check=True).stdout
    t, d, b = (int(x) for x in out.splitlines()[1].split()[:3])
    return t, d, b


def sizes() -> list[list[str]]:
    rows = []
    for label, tool, obj in [
        ("RCX learner (qrng + qcore)", "h8300-hms-size", RCX_BUILD / "learner.o"),
        ("RCX firmware/core (+ tony, crc16)", "h8300-hms-size", RCX_BUILD / "core.o"),
        ("RCX learner RAM: table, core, task", "h8300-hms-size", RCX_BUILD / "tools" / "ram_probe.o"),
        ("RCX whole program (tonyq.lx)", "h8300-hms-size", RCX_BUILD / "tonyq.dc1"),
        ("ARM7TDMI learner (qrng + qcore)", "arm-none-eabi-size", ARM_BUILD / "learner.o"),
        ("ARM7TDMI firmware/core", "arm-none-eabi-size", ARM_BUILD / "core.o"),
    ]:
        t, d, b = _size(tool, obj)
        rows.append([label, str(t), str(d), str(b)])
    return rows


def protocol_sizes() -> list[list[str]]:
    rows = []
    for label, tool, obj in [
        (
            "RCX: LNP payload codec with COBS, chunks, message bytes, brick link, store (no ISO-TP)",
            "h8300-hms-size",
            RCX_BUILD / "proto.o",
        ),
        ("RCX: whole program (core, app, protocol, HAL)", "h8300-hms-size", RCX_BUILD / "tonyq.dc1"),
        (
            "ARM7TDMI: all framings, ISO-TP and chunks, codecs, brick link",
            "arm-none-eabi-size",
            ARM_BUILD / "proto.o",
        ),
    ]:
        t, d, b = _size(tool, obj)
        rows.append([label, str(t), str(d), str(b)])
    return rows
