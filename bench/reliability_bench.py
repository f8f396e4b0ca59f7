"""`make bench` (reliability part): table uploads and dumps between the host
and the C brick over byte links that drop, flip and duplicate a share of
their bytes (both ways), with the chunked transfers' selective repeat.

For each link and rate: how many transfers complete within the issue's
limits (1%: 10 s, 5%: 30 s, 10%: 60 s, 0.1%: 10 s), their times, the bytes
on the wire each took, the chunk size the host settled on, and the two
counts that must be 0: corrupted tables accepted (by either side) and
brick state that changed without being asked (parameters, node, running,
task, mode). Writes bench/results/reliability.md.

    python -m bench.reliability_bench [--quick]
"""

from __future__ import annotations

import statistics
import sys
import time

from rich.console import Console

from brickrl.protocol.cbrick import Faults
from brickrl.protocol.chunked import MIN_CHUNK, goodput
from brickrl.protocol.client import ProtocolError
from brickrl.protocol.loopback import open_link

from .core_bench import write

LINKS = [
    ("pty-fd", "pty, 64-byte frames"),
    ("pty", "pty, 8-byte frames"),
    ("lnp-fd", "LNP framing (IR timing), 64-byte frames"),
    ("tcp-fd", "TCP, 64-byte frames"),
]
RATES = [0.001, 0.01, 0.05, 0.10]
LIMIT = {0.001: 10.0, 0.01: 10.0, 0.05: 30.0, 0.10: 60.0}


def _state(link) -> tuple[object, ...]:  # type: ignore[no-untyped-def]
    b = link.brick
    return (b.params(), b.so.bs_node(), b.so.bs_running(), b.task(), b.greedy())


def cell(kind: str, rate: float, n: int, seed: int) -> dict[str, object]:
    times: list[float] = []
    wire: list[int] = []
    rounds: list[int] = []
    done = corrupt = changed = 0
    with open_link(kind, faults=Faults(rate, seed)) as link:
        client, brick = link.client, link.brick
        client.transfer_budget = LIMIT[rate]
        before = _state(link)
        for k in range(n):
            table = bytes((i * 7 + k * 13 + seed) & 0xFF for i in range(216))
            for what in ("upload", "dump"):
                start, bytes0 = time.monotonic(), link.counters["host_bytes"] + link.counters["brick_bytes"]
                try:
                    if what == "upload":
                        client.upload_table(table, 24, 9)
                        corrupt += brick.table() != table
                    else:
                        corrupt += client.dump_table().table != brick.table()
                    ok = True
                except ProtocolError:
                    ok = False
                took = time.monotonic() - start
                if ok and took <= LIMIT[rate]:
                    done += 1
                times.append(took)
                rounds.append(client.last_transfer["begins"] + client.last_transfer["rounds"])
                wire.append(link.counters["host_bytes"] + link.counters["brick_bytes"] - bytes0)
                changed += _state(link) != before
        chunk = client.chunk_sizer.chunk()
        err = client.chunk_sizer.byte_error
    return {
        "done": done,
        "total": 2 * n,
        "median": statistics.median(times),
        "max": max(times),
        "wire": statistics.median(wire),
        "rounds": statistics.median(rounds),
        "rounds_max": max(rounds),
        "chunk": chunk,
        "err": err,
        "corrupt": corrupt,
        "changed": changed,
    }


def upload_air_floor(kind: str, rate: float, size: int = 236) -> tuple[int, float]:
    """The least air time a signed upload of `size` bytes can take on a
    half-duplex link with this byte damage: every chunk frame sent until
    one copy is whole, no frame wasted, no handshake counted, at the chunk
    that carries the most data per wire byte (ChunkSizer's goodput, the
    link's real overheads). (chunk, seconds)."""
    with open_link(kind) as link:
        sizer, timing = link.client.chunk_sizer, link.client.timing
        assert timing is not None
        best = max(range(MIN_CHUNK, sizer.max_chunk + 1), key=lambda c: goodput(c, sizer.overhead, rate))
        return best, size / goodput(best, sizer.overhead, rate) * timing.byte_time


def main(quick: bool = False) -> None:
    t0 = time.time()
    rows = []
    for kind, label in LINKS:
        for rate in RATES:
            n = 3 if quick else (10 if rate <= 0.01 else 5)
            r = cell(kind, rate, n, seed=int(rate * 1000) + 11)
            rows.append(
                [
                    label,
                    f"{rate:.1%}",
                    f"{r['done']} / {r['total']} within {LIMIT[rate]:.0f} s",
                    f"{r['median']:.2f} s",
                    f"{r['max']:.2f} s",
                    f"{r['rounds']:.0f} ({r['rounds_max']})",
                    f"{r['wire']:,.0f}",
                    str(r["chunk"]),
                    f"{r['err']:.3f}",
                    str(r["corrupt"]),
                    str(r["changed"]),
                ]
            )
            print(" | ".join(rows[-1]), flush=True)
    head = [
        "link",
        "bytes damaged",
        "transfers complete",
        "median time",
        "longest",
        "attempts: begins + rounds (median, most)",
        "wire bytes (median, both ways)",
        "chunk at the end",
        "byte error the host measured",
        "corrupted tables accepted",
        "state changes not asked for",
    ]
    notes = [
        "Each transfer is a 24 x 9 table (228 bytes with header and CRC), alternately uploaded and dumped; "
        "the damage (a third of it drops, a third flips, a third duplicates a byte) hits both directions. "
        "A new link starts with 61-byte chunks (5 on 8-byte frames) and learns the error rate from its first "
        "transfers, which are the slowest.",
        "Attempts: the XferBegins a transfer sent (each with its copies) plus its rounds of chunks (all "
        "chunks, then each resend of the missing ones); a clean transfer is 2.",
        "The LNP link is a pty with the IR tower's 2400-baud timing: every wait and the listen-before-talk "
        "are sized for IR, so it is the slowest.",
    ]
    for rate in (0.05, 0.10):
        chunk, floor = upload_air_floor("lnp-fd", rate)
        notes.append(
            f"The floor on IR at {rate:.0%}: a signed upload's chunk frames alone, each sent until one "
            f"copy is whole and none wasted, take {floor:.0f} s of air at the best chunk ({chunk} bytes; "
            "2400 baud 8O1, its header, trailer and LNP framing), before any handshake: no retry scheme "
            "does better without forward error correction."
        )
    title = "Reliability: table transfers over damaged byte links"
    sections = [("Uploads and dumps under byte damage", head, rows)]
    write(Console(), "reliability.md", title, sections, notes, t0)


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
