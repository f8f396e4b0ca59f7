"""`make bench`: the core's and the protocol's benchmarks. Prints the tables
and writes them to bench/results/core.md and protocol.md (the README quotes
those files). `python -m bench.core_bench protocol` runs one part."""

from __future__ import annotations

import platform
import sys
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

from brickrl.paths import RCX_BUILD

from . import rcx_stack
from .cliff_table import cliff_rows
from .perf_table import instructions_per_step, protocol_sizes, sizes, throughput
from .protocol_bench import HEAD as PROTO_HEAD
from .protocol_bench import rows as protocol_rows

RESULTS = Path(__file__).parent / "results"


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


def write(console: Console, name: str, title: str, sections: list, notes: list[str], t0: float) -> None:
    text = [
        f"# {title}\n\nMade by `make bench` on {time.strftime('%Y-%m-%d')}, "
        f"{platform.machine()}, Python {platform.python_version()}, in {time.time() - t0:.0f} s.\n"
    ]
    for sec_title, h, r in sections:
        show(console, sec_title, h, r)
        text.append(markdown(sec_title, h, r))
    text += [f"- {n}\n" for n in notes]
    for n in notes:
        console.print(n)
    out = RESULTS / name
    out.write_text("\n".join(text))
    console.print(f"written to {out}")


def core(console: Console) -> None:
    t0 = time.time()
    sections = []
    rows, notes, diag = cliff_rows()
    head = ["algorithm", "alpha", "float64", "int8 stochastic", "gap", "int8 floor", "gap", "int8 half-up"]
    sections.append(
        ("Cliff walking, mean online return of episodes 401-500 (50 runs, ± standard error)", head, rows)
    )
    sections.append(
        (
            "What the returns are made of (episodes 401-500): usual return and share of episodes "
            "with a fall into the cliff",
            ["algorithm", "alpha", "float64", "int8 stochastic", "int8 floor"],
            diag,
        )
    )
    sections.append(
        (
            "Instructions per select+update (host build, valgrind callgrind)",
            ["rule / rounding", "instructions per step"],
            instructions_per_step(),
        )
    )
    sections.append(
        ("Steps per second (this machine, one run)", ["learner", "learners", "steps/s"], throughput())
    )
    sections.append(("Code and RAM size (bytes)", ["part", "text", "data", "bss"], sizes()))
    st = rcx_stack.measure(RCX_BUILD / "tonyq.dc1")
    sections.append(
        (
            "RCX stack, worst case from the disassembly (bench/rcx_stack.py)",
            ["part", "bytes"],
            [
                ["main loop, deepest call path", str(st["main"])],
                ["LNP packet handler, on the same stack", str(st["isr"])],
                [f"with kernel allowances, of the .lx's {st['stack']}", str(st["total"])],
            ],
        )
    )
    notes.append("RCX stack's deepest path: " + " -> ".join(str(x) for x in st["main_path"]))
    write(console, "core.md", "Core benchmark", sections, notes, t0)


def protocol(console: Console) -> None:
    t0 = time.time()
    sections = [
        ("One 216-byte table dump on a clean link: request, answer, transfer", PROTO_HEAD, protocol_rows()),
        ("Brick protocol code and RAM (bytes)", ["part", "text", "data", "bss"], protocol_sizes()),
    ]
    notes = [
        "Byte links (LNP, stream) carry tables in chunks (XferBegin, its Ack, the DownChunks); CAN in "
        "ISO-TP (Control dump, the brick's frames, the host's flow control). Wire bytes count every byte "
        "of those with each transport's framing; CAN bits are counted without stuff bits.",
        "The IR goal is 1.25 x the wire's time for 216 bytes (0.99 s at 218 B/s).",
    ]
    write(console, "protocol.md", "Protocol benchmark", sections, notes, t0)


def lightroom(console: Console) -> None:
    from .lightroom_bench import (
        BUDGET_HEAD,
        HARD_HEAD,
        LEARN_HEAD,
        SAME_HEAD,
        THROUGHPUT_HEAD,
        hard_rooms,
        learning,
        throughput,
    )

    t0 = time.time()
    rows, budgets, same, notes = learning()
    hard, hard_notes = hard_rooms()
    notes += hard_notes
    sections = [
        ("Training throughput, control steps per second (one run)", THROUGHPUT_HEAD, throughput()),
        ("What training leaves on the brick in the default room, on held-out test starts", LEARN_HEAD, rows),
        ("The reflex task in the hard rooms: the table the brick ends with", HARD_HEAD, hard),
        (
            "Seeds (of 16) whose table at that step finds the light on 95% of test starts, frozen",
            BUDGET_HEAD,
            budgets,
        ),
        ("One seed's kept table through each path", SAME_HEAD, same),
    ]
    write(console, "lightroom.md", "Light-room benchmark", sections, notes, t0)


def link(console: Console) -> None:
    from .link_bench import LINK_HEAD, link_rows

    t0 = time.time()
    rows, notes = link_rows()
    sections = [("Talking to a learning brick (one run)", LINK_HEAD, rows)]
    write(console, "link.md", "Link benchmark", sections, notes, t0)


def main() -> None:
    console = Console()
    parts = sys.argv[1:] or ["core", "protocol", "lightroom", "link"]
    for part in parts:
        {"core": core, "protocol": protocol, "lightroom": lightroom, "link": link}[part](console)


if __name__ == "__main__":
    main()
