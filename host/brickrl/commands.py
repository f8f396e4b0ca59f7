"""The commands that look at, move and watch tables: inspect, diff, export,
plot, upload, monitor, run and evaluate (wired up in cli.py)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from rich.console import Console

from .tablelog import read_log


def _bus(args: argparse.Namespace):  # type: ignore[no-untyped-def]
    import can

    try:
        return can.Bus(interface=args.interface, channel=args.channel)
    except (can.CanError, ValueError, ImportError) as e:
        raise ValueError(f"cannot open {args.interface} {args.channel}: {e}") from e


def cmd_inspect(args: argparse.Namespace, console: Console) -> int:
    from .snapshot import load
    from .tableview import inspect

    sys.stdout.write(inspect(load(args.file, args.step, args.salvage)))
    return 0


def cmd_diff(args: argparse.Namespace, console: Console) -> int:
    from .snapshot import load
    from .tableview import diff

    sys.stdout.write(diff(load(args.a, salvage=args.salvage), load(args.b, salvage=args.salvage)))
    return 0


def cmd_export(args: argparse.Namespace, console: Console) -> int:
    from .snapshot import load
    from .tableexport import export

    snap = load(args.file, args.step, args.salvage)
    export(snap, Path(args.out))
    console.print(f"{snap.label} -> {args.out}")
    return 0


def cmd_plot(args: argparse.Namespace, console: Console) -> int:
    from .snapshot import load
    from .tableplots import heatmap, learning_curve, policy

    snap = load(args.file, args.step, args.salvage)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    heatmap(snap, out / "heatmap.png")
    policy(snap, out / "policy.png")
    made = ["heatmap.png", "policy.png"]
    if args.file.endswith(".qlog") and learning_curve(read_log(args.file).records, out / "curve.png"):
        made.append("curve.png")
    console.print(f"written to {out}: {', '.join(made)}")
    return 0


def table_params(snap):  # type: ignore[no-untyped-def]
    """The core's bytes a table was trained with (its record's params), the
    light room's defaults for any it does not name; ValueError if bad."""
    from . import fixedpoint as fp
    from .tasks import LIGHT_DEFAULTS

    p = snap.meta.get("params") if isinstance(snap.meta.get("params"), dict) else {}
    d = LIGHT_DEFAULTS
    try:
        params = fp.Params(
            *(int(p.get(k, getattr(d, k))) for k in ("algo", "rounding", "alpha", "gamma", "epsilon", "seed"))
        )
    except (TypeError, ValueError) as e:
        raise ValueError(f"{snap.label}: parameters {p} are not the core's bytes") from e
    if params.check():
        raise ValueError(f"{snap.label}: parameters out of range: {params.describe()}")
    return params


def cmd_upload(args: argparse.Namespace, console: Console) -> int:
    from .protocol.client import BrickClient
    from .snapshot import load
    from .tasks import task_for_shape

    snap = load(args.file, args.step, args.salvage)
    task = task_for_shape(snap.n_states, snap.n_actions, snap.label) if args.set_task else None
    bus = _bus(args)
    try:
        with BrickClient(bus, node=args.node, fd=args.fd) as brick:
            pong = brick.ping()
            if (pong["n_states"], pong["n_actions"]) != (snap.n_states, snap.n_actions):
                if task is None:
                    raise ValueError(
                        f"node {args.node} runs a {pong['n_states']}x{pong['n_actions']} task and "
                        f"{snap.label} is {snap.n_states}x{snap.n_actions}: --set-task switches the brick "
                        "to the table's task (with the table's parameters) first"
                    )
                p = table_params(snap)
                brick.set_params(p.algo, p.rounding, p.alpha, p.gamma, p.epsilon, task.id)
                console.print(f"node {args.node} switched to the {task.name} task")
            brick.upload_table(snap.table, snap.n_states, snap.n_actions)
            if args.greedy:
                brick.control("greedy")
    finally:
        bus.shutdown()
    console.print(f"{snap.label} uploaded to node {args.node}, verified and applied by the brick")
    if args.greedy:
        console.print("the brick is in greedy mode: it acts on this table without exploring or learning")
    return 0


def cmd_monitor(args: argparse.Namespace, console: Console) -> int:
    from .monitor import run
    from .protocol.client import BrickClient, ProtocolError

    bus = _bus(args)
    try:
        with BrickClient(bus, node=args.node, fd=args.fd) as brick:
            brick.ping()
            heard = run(brick, console, args.duration, args.dump_every, args.plain)
    finally:
        bus.shutdown()
    if heard.nothing:
        raise ProtocolError(
            f"node {args.node} answered Ping, then sent no telemetry, status or table "
            f"({heard.failed_dumps} dumps failed): is the link dropping its frames?"
        )
    if heard.failed_dumps and not heard.dumps:
        raise ProtocolError(f"node {args.node}: every table dump failed ({heard.failed_dumps})")
    return 0


def cmd_run(args: argparse.Namespace, console: Console) -> int:
    from .run_brick import run_brick

    bus = _bus(args)
    try:
        return run_brick(args, console, bus)
    finally:
        bus.shutdown()


def cmd_evaluate(args: argparse.Namespace, console: Console) -> int:
    from rich.table import Table

    from lightroom import load_room

    from . import evaluation as ev
    from .snapshot import load
    from .tasks import task_for_shape

    snap = load(args.file, args.step, args.salvage)
    task = task_for_shape(snap.n_states, snap.n_actions, snap.label)
    room = load_room(args.room)
    if args.starts < 1:
        raise ValueError(f"--starts {args.starts}: at least one start")
    if args.seed == ev.VALIDATION_SEED:
        console.print(
            f"[yellow]note:[/] start seed {args.seed} holds the validation starts that chose kept tables"
        )
    params = table_params(snap)
    rows = [
        (
            f"{snap.label}, frozen (greedy)",
            ev.greedy_scores(snap.table, task, room, args.starts, args.seed)[0],
        ),
        (
            f"{snap.label}, still learning ({params.describe()})",
            ev.learning_scores(snap.table, task, params, room, args.starts, args.seed)[0],
        ),
        (
            "tabula rasa: an empty table learning online",
            ev.tabula_rasa(task, params, room, args.starts, args.seed),
        ),
    ]
    base = ev.baseline_scores(room, args.starts, args.seed)
    rows += [("Braitenberg (crossed wiring)", base["Braitenberg"]), ("random", base["random"])]
    if args.json:
        keys = ["frozen", "learning", "tabula_rasa", "braitenberg", "random"]
        print(json.dumps({k: s.as_dict() for k, (_, s) in zip(keys, rows, strict=True)}, indent=1))
        return 0
    t = Table(
        title=f"{task.name} task, room '{room.name}': {args.starts} starts (seed {args.seed}), "
        f"{room.time_limit:.0f} s limit"
    )
    for col in ("policy", "success rate", "median time (found)", "median time (all starts)"):
        t.add_column(col)
    for name, s in rows:
        t.add_row(
            name,
            f"{s.success_rate:.0%}",
            "-" if s.median_time is None else f"{s.median_time:.1f} s",
            "-" if s.median_all is None else f"{s.median_all:.1f} s",
        )
    console.print(t)
    return 0


def cmd_flash(args: argparse.Namespace, console: Console) -> int:
    from .flash import FlashError, flash

    try:
        done = flash(
            Path(args.file),
            args.tty,
            args.program,
            args.firmware,
            args.retries,
            console.print,
            args.slow,
            args.run,
        )
    except FlashError as e:
        print(f"brickrl flash: {e}", file=sys.stderr)
        return 1
    console.print(done)
    return 0
