"""`make bench` (start-up part): what the installed wheel's Gymnasium hook
(sim/_gym_hook.py, run from brickrl_sim-gym.pth at every Python start-up)
costs a Python start that never imports Gymnasium.

Measured here, in the checkout's venv, by importing the hook as the .pth
does: its own import time from `python -X importtime` (the hook module's
cumulative time, its package's included; median of RUNS starts), and the wall time
of a whole start with and without it (median of RUNS each, interleaved).
The goal is < 5 ms. Writes bench/results/startup.md."""

from __future__ import annotations

import statistics
import subprocess
import sys
import time
from pathlib import Path

RESULTS = Path(__file__).parent / "results"
RUNS = 41
HOOK = "import brickrl_sim._gym_hook"


def hook_import_us() -> list[int]:
    """Microseconds the hook and its package take to import, one per start."""
    out = []
    for _ in range(RUNS):
        err = subprocess.run(
            [sys.executable, "-X", "importtime", "-c", HOOK], capture_output=True, text=True, check=True
        ).stderr
        total = 0
        for line in err.splitlines():
            # import time: self [us] | cumulative | imported package
            parts = [p.strip() for p in line.removeprefix("import time:").split("|")]
            if len(parts) == 3 and parts[2] == "brickrl_sim._gym_hook":  # cumulative: its package too
                total += int(parts[1])
        out.append(total)
    return out


def start_ms(code: str) -> float:
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True)
    return (time.perf_counter() - t) * 1e3


def main() -> None:
    imports = hook_import_us()
    plain, hooked = [], []
    for _ in range(RUNS):
        plain.append(start_ms("pass"))
        hooked.append(start_ms(HOOK))

    def modules(code: str) -> set[str]:
        out = subprocess.run(
            [sys.executable, "-c", code + "\nimport sys; print(' '.join(sys.modules))"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        return set(out.split())

    loaded = " ".join(sorted(modules(HOOK) - modules("pass"))) or "none"
    rows = [
        (
            "the hook's import (brickrl_sim + _gym_hook), -X importtime",
            f"{statistics.median(imports) / 1e3:.2f} ms",
            f"min {min(imports) / 1e3:.2f} ms, max {max(imports) / 1e3:.2f} ms",
        ),
        (
            "a Python start, `-c pass`",
            f"{statistics.median(plain):.1f} ms",
            f"min {min(plain):.1f} ms, max {max(plain):.1f} ms",
        ),
        (
            "a Python start with the hook",
            f"{statistics.median(hooked):.1f} ms",
            f"min {min(hooked):.1f} ms, max {max(hooked):.1f} ms",
        ),
        (
            "difference (medians; minimums)",
            f"{statistics.median(hooked) - statistics.median(plain):+.1f} ms",
            f"{min(hooked) - min(plain):+.1f} ms",
        ),
        ("modules the hook adds to a start", loaded, "no Gymnasium, numpy or room"),
    ]
    text = "\n".join(
        [
            "# Start-up benchmark",
            "",
            f"{RUNS} starts each, medians; Python {sys.version.split()[0]}, the checkout's venv (editable",
            "install: the package is found through setuptools' editable finder, a little slower than",
            "site-packages). Goal: the hook costs a start that never imports Gymnasium < 5 ms.",
            "",
            "| measure | median | spread |",
            "|---|---|---|",
            *(f"| {a} | {b} | {c} |" for a, b, c in rows),
            "",
        ]
    )
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "startup.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
