"""`make bench` (emulated RCX part): the real keyed tonyq.lx on brickOS on
brickEmu, talked to through its IR medium at 2400 baud (tests/rcx_rig.py),
beside the IR model's figures (bench/results/link.md, reliability.md).

- download: `dll` of the program, seconds;
- pings answered at the first try, of 100 (no retry: 1.5 s each);
- table dumps, median and p95 of 20; an upload and a Control, median of 5;
- control steps a second while the host talks (Status steps over host
  time; brickEmu's clock runs at 0.999 of it);
- free memory while it runs, walked from the kernel's block chain in a
  snapshot of the brick's RAM (brickos_memory.py), beside the budget's.

    python -m bench.rcx_bench
"""

from __future__ import annotations

import statistics
import tempfile
import time
from datetime import date
from pathlib import Path

import numpy as np
from tests.rcx_rig import SENDER_STACK, Rig, started_rig

from brickrl.brick import brickos_memory as bm

OUT = Path(__file__).parent / "results" / "rcx.md"


def _timed(f) -> float:  # type: ignore[no-untyped-def]
    t = time.monotonic()
    f()
    return time.monotonic() - t


def _p95(xs: list[float]) -> float:
    return sorted(xs)[max(0, round(0.95 * len(xs)) - 1)]


def _steps(rig: Rig) -> tuple[int, float]:
    from tests.rcx.test_on_brickos import _drain, _status

    _drain(rig)
    s = _status(rig)
    return int(s["steps"]), time.monotonic()


def measure(rig: Rig) -> list[tuple[str, str, str]]:
    c = rig.client
    assert c is not None
    rows: list[tuple[str, str, str]] = [
        ("download (`dll`, keyed tonyq.lx)", f"{rig.download_s:.1f} s (try {rig.dll_tries})", "")
    ]
    c.ping()  # the host learns the brick's counter: its frames are taken from here on
    s0 = _steps(rig)
    b0 = rig.brick_clock()
    first = 0
    retries, c.retries = c.retries, 0  # each Ping once: a miss is counted, not retried
    try:
        for _ in range(100):
            try:
                c.ping()
                first += 1
            except Exception:
                pass
    finally:
        c.retries = retries
    rows.append(("pings answered at the first try", f"{first} of 100", ">= 99"))
    dumps = [_timed(c.dump_table) for _ in range(20)]
    rows.append(("table dump, median", f"{statistics.median(dumps):.2f} s", "<= 2.5 s"))
    rows.append(("table dump, p95", f"{_p95(dumps):.2f} s", ""))
    table = np.random.default_rng(1).integers(-128, 128, 216).astype(np.int8).tobytes()
    ups = [_timed(lambda: c.upload_table(table, 24, 9)) for _ in range(5)]
    rows.append(("table upload, median of 5", f"{statistics.median(ups):.2f} s", ""))
    cmds = [_timed(lambda: c.control("learn")) for _ in range(5)]
    rows.append(("Control (learn), median of 5", f"{statistics.median(cmds):.2f} s", ""))
    b1 = rig.brick_clock()
    s1 = _steps(rig)
    rate = 1000 * (b1[0] - b0[0]) / (b1[1] - b0[1])
    host = (s1[0] - s0[0]) / (s1[1] - s0[1])
    rows.append(
        (
            "control steps a second while talking",
            f"{rate:.3f} ({b1[0] - b0[0]} steps in {(b1[1] - b0[1]) / 1000:.1f} s of its clock)",
            "10.0 +- 1%",
        )
    )
    rows.append(("the same by the host's clock, from Status (held while the host talks)", f"{host:.2f}", ""))
    free, largest = bm.free_bytes(heap_now(rig))
    model = bm.check(rig.lx, [SENDER_STACK])
    rows.append(("free memory while running (largest block)", f"{free} B ({largest} B)", ">= 1024 B"))
    rows.append(("the budget's figure for it (brickos_memory.py)", f"{model.free_running} B", ""))
    return rows


def heap_now(rig: Rig) -> list:  # type: ignore[type-arg]
    from tests.rcx_emu import heap

    return heap(rig.rcx)


def ir_model() -> dict[str, str]:
    """The IR model's row of link.md (the C brick over a modelled IR medium)."""
    link = OUT.with_name("link.md")
    if not link.exists():
        return {}
    lines = link.read_text().splitlines()
    head = next((ln for ln in lines if ln.startswith("| link |")), "")
    row = next((ln for ln in lines if ln.startswith("| IR medium, LNP")), "")
    cells = dict(zip([c.strip() for c in head.split("|")], [c.strip() for c in row.split("|")], strict=False))
    return {
        "pings answered at the first try": cells.get("pings 1st try", ""),
        "table dump, median": cells.get("dump median", ""),
        "table dump, p95": cells.get("dump p95", ""),
        "Control (learn), median of 5": cells.get("commands median", ""),
        "control steps a second while talking": cells.get("brick steps/s (its clock)", ""),
    }


def main() -> None:
    with tempfile.TemporaryDirectory() as d, started_rig(Path(d)) as rig:
        rows = measure(rig)
    model = ir_model()
    lines = [
        "# The real program on an emulated RCX",
        "",
        f"`python -m bench.rcx_bench`, {date.today()}: brickEmu (Debian's brickOS.srec, unchanged) "
        "running the "
        "keyed `tonyq.lx`, downloaded with `dll` and talked to by the host through brickEmu's IR medium, "
        "the tower's writes paced to 2400 baud. The IR model's figures: link.md, reliability.md.",
        "",
        "| figure | emulated RCX | IR model (link.md) | goal |",
        "|---|---|---|---|",
        *[f"| {a} | {b} | {model.get(a, '')} | {c} |" for a, b, c in rows],
        "",
    ]
    OUT.write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
