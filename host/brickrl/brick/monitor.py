"""`brickrl monitor`: a live view of a running brick or emulator: the last
control step and the table, refreshed in place by periodic dumps."""

from __future__ import annotations

import queue
import time
from collections.abc import Callable
from dataclasses import dataclass

from rich.console import Console, Group
from rich.live import Live
from rich.table import Table
from rich.text import Text

from brickrl.protocol.client import BrickClient, ProtocolError
from brickrl.tables.snapshot import Snapshot
from brickrl.tables.view import greedy


def table_view(s: Snapshot, previous: bytes | None) -> Table:
    t = Table(show_edge=False, pad_edge=False, box=None)
    t.add_column("state")
    t.add_column("greedy")
    for a in range(s.n_actions):
        t.add_column(str(a), justify="right")
    best, ties = greedy(s.q)
    prev = None if previous is None else Snapshot(previous, s.n_states, s.n_actions, "").q
    for i in range(s.n_states):
        cells = []
        for j in range(s.n_actions):
            v = int(s.q[i, j])
            changed = prev is not None and int(prev[i, j]) != v
            cells.append(Text(str(v), style="bold yellow" if changed else ""))
        t.add_row(s.state_name(i), s.action_name(int(best[i])) + ("*" if ties[i] else ""), *cells)
    return t


@dataclass
class Heard:
    telemetry: int = 0
    status: int = 0
    refused: int = 0  # frames the brick refused (Status errors, counted up since the first Status)
    dumps: int = 0
    failed_dumps: int = 0

    @property
    def nothing(self) -> bool:
        return not (self.telemetry or self.status or self.dumps)


def run(
    client: BrickClient,
    console: Console,
    duration: float | None,
    dump_every: float,
    plain: bool,
    clock: Callable[[], float] = time.monotonic,
) -> Heard:
    """What came from the brick while watching it."""
    start = clock()
    heard = Heard()
    last: dict[str, object] = {}
    shown = 0
    snap: Snapshot | None = None
    prev: bytes | None = None
    next_dump = start
    errors_at: int | None = None  # Status's errors (mod 256) when last heard

    def render() -> Group:
        head = Text(f"node {client.node}  ")
        if last:
            name = snap.state_name(int(last["state"])) if snap else f"state {last['state']}"
            act = snap.action_name(int(last["action"])) if snap else f"action {last['action']}"
            head.append(
                f"step {last['step']}  state {name}  action {act}  reward {last['reward']}"
                f"  {'explore' if last['explored'] else 'greedy'}"
            )
        else:
            head.append("waiting for telemetry")
        if heard.refused:
            head.append(f"  refused {heard.refused} frames", style="bold red")
        parts: list[object] = [head]
        if snap is not None:
            parts.append(table_view(snap, prev))
        return Group(*parts)

    live = None if plain else Live(render(), console=console, refresh_per_second=8)
    if live:
        live.start()
    try:
        while duration is None or clock() - start < duration:
            try:
                msg = client.telemetry.get(timeout=0.05)
                if msg["kind"] == "Status":
                    heard.status += 1
                    errors = int(msg["errors"])
                    new = 0 if errors_at is None else (errors - errors_at) % 256
                    errors_at, heard.refused = errors, heard.refused + new
                    if plain:
                        console.print(f"status: steps {msg['steps']}, running {msg['running']}")
                    if new:  # unsigned, badly signed, stale or of no CAN FD length: someone else's
                        console.print(
                            f"refused {new} frame{'s' * (new > 1)} since the last status "
                            "(unsigned, badly signed, stale or malformed): another host, or an attack?",
                            markup=False,
                        )
                if msg["kind"] == "Telemetry":
                    last = msg
                    shown += 1
                    if plain:
                        console.print(
                            f"step {msg['step']} state {msg['state']} action {msg['action']} "
                            f"reward {msg['reward']} {'explore' if msg['explored'] else 'greedy'}"
                        )
            except queue.Empty:
                pass
            if clock() >= next_dump:
                next_dump = clock() + dump_every
                try:
                    d = client.dump_table()
                except ProtocolError as e:
                    heard.failed_dumps += 1
                    console.print(f"[yellow]dump failed:[/] {e}")
                else:
                    heard.dumps += 1
                    prev = snap.table if snap else None
                    snap = Snapshot(d.table, d.n_states, d.n_actions, f"node {client.node}", d.steps)
                    if plain:
                        lo, hi = int(snap.q.min()), int(snap.q.max())
                        console.print(f"table at step {d.steps}: values {lo}..{hi}")
            if live:
                live.update(render())
    finally:
        if live:
            live.stop()
    heard.telemetry = shown
    return heard
