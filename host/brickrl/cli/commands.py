"""The commands that look at, move and watch tables: inspect, diff, export,
plot, upload, monitor, run and evaluate (wired up in cli/main.py)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rich.console import Console

from brickrl import stops
from brickrl.brick.keys import default_key_file, key_for_emulator, load_key
from brickrl.jsonout import emit
from brickrl.tables.tablelog import read_log

BYTE_LINKS = ("brickrl-stream", "brickrl-lnp")


def check_channel(interface: str, channel: str) -> None:
    """A byte link's device must be there before anything is opened,
    created or printed (a URL such as socket://host:port is tried as it is)."""
    if interface not in BYTE_LINKS or "://" in channel:
        return
    if not Path(channel).exists():
        raise ValueError(
            f"cannot open {interface} {channel}: no such device (is the IR tower or serial adapter "
            "plugged in? `brickrl emulate` serves an emulated brick and prints the channel to pass)"
        )


def _bus(args: argparse.Namespace):  # type: ignore[no-untyped-def]
    import can

    check_channel(args.interface, args.channel)
    try:
        return can.Bus(interface=args.interface, channel=args.channel)
    except (can.CanError, ValueError, ImportError) as e:
        raise ValueError(f"cannot open {args.interface} {args.channel}: {e}") from e


def cmd_inspect(args: argparse.Namespace, console: Console) -> int:
    from brickrl.tables.snapshot import load
    from brickrl.tables.view import inspect, inspect_doc

    snap = load(args.file, args.step, args.salvage)
    if getattr(args, "json", False):
        emit({"file": args.file, **inspect_doc(snap)})
    else:
        sys.stdout.write(inspect(snap))
    return 0


def cmd_diff(args: argparse.Namespace, console: Console) -> int:
    from brickrl.tables.snapshot import load
    from brickrl.tables.view import diff, diff_doc

    a, b = load(args.a, salvage=args.salvage), load(args.b, salvage=args.salvage)
    if getattr(args, "json", False):
        emit(diff_doc(a, b))
    else:
        sys.stdout.write(diff(a, b))
    return 0


def cmd_export(args: argparse.Namespace, console: Console) -> int:
    from brickrl.tables.export import export, is_stdout
    from brickrl.tables.snapshot import load

    snap = load(args.file, args.step, args.salvage)
    export(snap, args.out, args.format)
    # the table itself on stdout: the line that says so goes to stderr
    say = console if not is_stdout(args.out) else Console(stderr=True)
    say.print(f"{snap.label} -> {args.out}", markup=False)  # a path with "[/]" is no markup
    return 0


def cmd_plot(args: argparse.Namespace, console: Console) -> int:
    from rich.markup import escape

    from brickrl.tables.plots import heatmap, plot_name, policy, training_record
    from brickrl.tables.snapshot import load

    snap = load(args.file, args.step, args.salvage)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    # Named after the run (and the record's step): plotting another run
    # into the same folder never overwrites these.
    name = plot_name(args.file, args.step)
    made = [f"{name}-heatmap.png", f"{name}-policy.png"]
    heatmap(snap, out / made[0])
    policy(snap, out / made[1])
    log_file = args.file.rsplit(":", 1)[0] if ":" in args.file else args.file
    # what the records say of training (exploring): named apart from the
    # learning curve train draws on held-out starts (learning-curve.png)
    if log_file.endswith(".qlog") and training_record(
        read_log(log_file).records, out / f"{name}-while-training.png", title=name
    ):
        made.append(f"{name}-while-training.png")
    console.print(f"written to {escape(str(out))}: {escape(', '.join(made))}")
    return 0


def table_params(snap):  # type: ignore[no-untyped-def]
    """The core's bytes a table was trained with (its record's params), the
    light room's defaults for any it does not name; ValueError if bad."""
    from brickrl.core import fixedpoint as fp
    from brickrl.tasks.registry import LIGHT_DEFAULTS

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
    from brickrl.protocol.client import BrickClient
    from brickrl.tables.snapshot import load
    from brickrl.tasks.registry import task_for

    snap = load(args.file, args.step, args.salvage)
    task = task_for(snap.n_states, snap.n_actions, snap.task_id, snap.label) if args.set_task else None
    bus = _bus(args)
    try:
        with BrickClient(bus, node=args.node, fd=args.fd, key=load_key(args.key_file)) as brick:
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
    done = f"{snap.label} uploaded to node {args.node}, verified and applied by the brick"
    console.print(done, markup=False)
    if args.greedy:
        console.print("the brick is in greedy mode: it acts on this table without exploring or learning")
    return 0


def cmd_monitor(args: argparse.Namespace, console: Console) -> int:
    from brickrl.brick.monitor import run
    from brickrl.protocol.client import BrickClient, ProtocolError

    bus = _bus(args)
    try:
        with BrickClient(bus, node=args.node, fd=args.fd, key=load_key(args.key_file)) as brick:
            brick.ping()
            # a pipe or a file gets lines by itself: a live screen there prints nothing
            heard = run(brick, console, args.duration, args.dump_every, args.plain or not console.is_terminal)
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
    from brickrl.brick.run import run_brick
    from brickrl.cli.settings import run

    settings = run(args)  # a bad rate refused before the bus is opened
    bus = _bus(args)
    try:
        return run_brick(settings, console, bus)
    finally:
        bus.shutdown()


def cmd_evaluate(args: argparse.Namespace, console: Console) -> int:
    from rich.table import Table

    from brickrl.tables.snapshot import load
    from brickrl.tasks.registry import task_for
    from brickrl.training import evaluation as ev
    from brickrl_sim.lightroom import load_room

    snap = load(args.file, args.step, args.salvage)
    task = task_for(snap.n_states, snap.n_actions, snap.task_id, snap.label)
    room = load_room(args.room)
    if args.starts < 1:
        raise ValueError(f"--starts {args.starts}: at least one start")
    if args.seed == ev.VALIDATION_SEED:
        console.print(
            f"[yellow]note:[/] start seed {args.seed} holds the validation starts that chose kept tables"
        )
    params = table_params(snap)
    at_end = ev.rates_at(task, params, snap.step or 0)  # the reflex task's rates fall as it trains
    rows = [
        (
            f"{snap.label}, frozen (greedy)",
            ev.greedy_scores(snap.table, task, room, args.starts, args.seed)[0],
        ),
        (
            f"{snap.label}, still learning ({at_end.describe()})",
            ev.learning_scores(snap.table, task, at_end, room, args.starts, args.seed)[0],
        ),
        (
            "tabula rasa: an empty table learning online",
            ev.tabula_rasa(task, params, room, args.starts, args.seed),
        ),
    ]
    base = ev.baseline_scores(room, args.starts, args.seed)
    rows += [
        ("Braitenberg (crossed wiring)", base["Braitenberg"]),
        ("hand-written: seek the light, bump and turn", base["hand-written"]),
        ("random", base["random"]),
    ]
    if args.json:
        keys = ["frozen", "learning", "tabula_rasa", "braitenberg", "hand_written", "random"]
        emit(
            {
                **{k: s.as_dict() for k, (_, s) in zip(keys, rows, strict=True)},
                "policies": {k: name for k, (name, _) in zip(keys, rows, strict=True)},
                "file": args.file,
                "table": snap.label,
                "step": snap.step,
                "task": task.name,
                "room": room.name,
                "starts": args.starts,
                "seed": args.seed,
                "time_limit_s": room.time_limit,
                "params": params.as_dict(),
                "rule": params.describe(),
            }
        )
        return 0
    from rich.markup import escape

    from brickrl.training.light import fill_scores

    t = Table(
        title=f"{task.name} task, room '{escape(room.name)}': {args.starts} starts (seed {args.seed}), "
        f"{room.time_limit:.0f} s limit"
    )
    fill_scores(t, rows, room)
    console.print(t)
    return 0


def cmd_flash(args: argparse.Namespace, console: Console) -> int:
    from brickrl.brick.flash import FlashError, flash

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
            args.any_key,
        )
    except FlashError as e:
        print(f"brickrl flash: {e}", file=sys.stderr)
        return 1
    console.print(done)
    return 0


def cmd_pair(args: argparse.Namespace, console: Console) -> int:
    """A new key agreed with the brick over the air, taken only while a
    hand is on it and the code it shows is typed here; the key file changes
    only once the brick has taken the key (the old one stays until then)."""
    from brickrl.protocol import auth
    from brickrl.protocol.client import BrickClient

    path = Path(args.key_file) if args.key_file else default_key_file()
    old = auth.read_key(path) if path.exists() else None
    bus = _bus(args)

    def ask() -> str:
        print(f"the code node {args.node} shows: ", end="", file=sys.stderr, flush=True)
        line = sys.stdin.readline()
        if not line:
            raise ValueError("no code typed (standard input ended)")
        return line

    try:
        with BrickClient(bus, node=args.node, fd=args.fd, key=old) as brick:
            console.print(
                f"asking node {args.node} for a pairing code (an emulator started with --pair-open shows one)"
            )
            key = brick.pair(ask)
            auth.write_key(path, key)
    finally:
        bus.shutdown()
    console.print(f"node {args.node} paired; its key is in {path} (readable by you only)", markup=False)
    return 0


def _show_code(code: int | None) -> None:
    """The emulated brick's display, for pairing: the code to type at `brickrl pair`."""
    if code is None:
        print("the brick's display: no pairing code", flush=True)
    else:
        from brickrl.protocol.pairing import DIGITS

        print(f"the brick's display: pairing code {code:0{DIGITS}d} (type it at `brickrl pair`)", flush=True)


def cmd_emulate(args: argparse.Namespace, console: Console) -> int:
    """The emulated brick until Ctrl-C (or --duration): what `run`,
    `monitor` and `upload` talk to with no brick at hand."""
    import time

    from rich.markup import escape

    from brickrl.brick.emulator import Emulator
    from brickrl.paths import host_binary
    from brickrl_sim.lightroom import load_room

    room = load_room(args.room)
    host_binary("brick_emu")  # before anything starts or prints
    key_path = args.key_file or default_key_file()
    key = key_for_emulator(key_path)
    iface = "brickrl-lnp" if args.lnp else "brickrl-stream"
    forever = 2**62  # control steps: the simulator never ends the run
    emu = Emulator(
        room,
        forever,
        seed=args.seed,
        node=args.node,
        tcp=args.tcp is not None,
        port=args.tcp or 0,
        store=args.store,
        realtime=args.realtime,
        lnp=args.lnp,
        key=key,
        pair_open=args.pair_open,
        on_code=_show_code,
    )
    code = 0
    with emu:
        try:  # a signal from here on stops the brick in order, whatever was printed
            link = escape(emu.link)
            # The channel alone on the first line, for scripts: `head -1 | cut -d' ' -f2`.
            console.print(f"channel {link}")
            console.print(
                f"an emulated brick (node {args.node}, seed {args.seed}) in room '{escape(room.name)}', "
                f"{'LNP' if args.lnp else 'stream'} framing, paired with the key in {escape(str(key_path))}; "
                "Ctrl-C stops it. Talk to it with:\n"
                f"  brickrl monitor --interface {iface} --channel {link} --fd\n"
                f"  brickrl run --interface {iface} --channel {link} --fd --steps 3000\n"
                f"  brickrl upload TABLE --interface {iface} --channel {link} --fd"
            )
            sys.stdout.flush()
            end = None if args.duration is None else time.monotonic() + args.duration
            while end is None or time.monotonic() < end:
                if emu.proc.poll() is not None:
                    err = emu.proc.stderr.read() if emu.proc.stderr else ""
                    raise RuntimeError(f"brick_emu exited ({emu.proc.returncode}): {err.strip()}")
                time.sleep(0.2)
        except (KeyboardInterrupt, stops.Terminated) as e:
            code = stops.exit_code(e)
    console.print(f"stopped after {emu.stats().get('steps', 0)} control steps")
    return code
