"""`make bench`: the core's benchmark. Prints the tables and writes them to
bench/results/core.md (the README quotes that file)."""

from __future__ import annotations

import platform
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

from .cliff_table import cliff_rows
from .perf_table import instructions_per_step, sizes, throughput

OUT = Path(__file__).parent / "results" / "core.md"


def markdown(title: str, head: list[str], rows: list[list[str]]) -> str:
    lines = [f"### {title}", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def show(console: Console, title: str, head: list[str], rows: list[list[str]]) -> None:
    t = Table(title=title)
    for h in head:
        t.add_column(h)
    for r in rows:
        t.add_row(*r)
    console.print(t)


def main() -> None:
    console = Console()
    t0 = time.time()
    sections = []
    rows, notes, diag = cliff_rows()
    head = ["algorithm", "alpha", "float64", "int8 stochastic", "gap", "int8 floor", "gap", "int8 half-up"]
    sections.append(("Cliff walking, mean online return of episodes 401-500 (50 runs, ± standard error)",
                     head, rows))
    sections.append(("What the returns are made of (episodes 401-500): usual return and share of episodes "
                     "with a fall into the cliff", ["algorithm", "alpha", "float64", "int8 stochastic",
                                                    "int8 floor"], diag))
    sections.append(("Instructions per select+update (host build, valgrind callgrind)",
                     ["rule / rounding", "instructions per step"], instructions_per_step()))
    sections.append(("Steps per second (this machine, one run)",
                     ["learner", "learners", "steps/s"], throughput()))
    sections.append(("Code and RAM size (bytes)", ["part", "text", "data", "bss"], sizes()))
    text = [f"# Core benchmark\n\nMade by `make bench` on {time.strftime('%Y-%m-%d')}, "
            f"{platform.machine()}, Python {platform.python_version()}, in {time.time() - t0:.0f} s.\n"]
    for title, h, r in sections:
        show(console, title, h, r)
        text.append(markdown(title, h, r))
    text += [f"- {n}\n" for n in notes]
    for n in notes:
        console.print(n)
    OUT.write_text("\n".join(text))
    console.print(f"written to {OUT}")


if __name__ == "__main__":
    main()
