"""brickrl: train learners, and look at, compare, export and upload their
tables; watch a running brick."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from . import cliff
from . import fixedpoint as fp
from .corelib import CCore
from .mirror import QCore
from .tablefile import write_table
from .tablelog import LogError, TableLog, read_log
from .train_light import train_light

ALGOS = fp.ALGOS_BY_NAME
ROUNDINGS = fp.ROUNDINGS_BY_NAME


def train_cliff(args: argparse.Namespace, console: Console) -> int:
    """Built-in task until the light-room simulator lands: cliff walking,
    learned by the real C core (or the mirror with --mirror)."""
    params = fp.Params.from_rates(args.algo, args.rounding, args.alpha, args.gamma, args.epsilon, args.seed)
    core = (QCore if args.mirror else CCore)(cliff.N_STATES, cliff.N_ACTIONS, params)
    console.print(
        f"[bold]training[/] on cliff walking (4x12) with the "
        f"{'Python mirror' if args.mirror else 'C core'}: {params.describe()}"
    )
    returns: list[int] = []
    steps = 0
    out_dir = Path(args.out) / time.strftime("cliff-%Y%m%d-%H%M%S")
    out_dir.mkdir(parents=True, exist_ok=True)
    log = TableLog(out_dir / "tables.qlog")
    visits = [0] * cliff.N_STATES
    pdict = params.as_dict()
    source = f"{'mirror' if args.mirror else 'c-core'}:cliff"
    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total}"),
        TextColumn("{task.fields[info]}"),
        TimeElapsedColumn(),
        console=console,
        disable=not console.is_terminal and args.quiet,
    ) as bar:
        job = bar.add_task("episodes", total=args.episodes, info="")
        for ep in range(args.episodes):
            s, r, total = cliff.START, 0, 0
            core.episode_start()
            while True:
                out = core.step(s, r, s == cliff.GOAL)
                if out is None:
                    break
                visits[s] += 1
                s2, rr = cliff.move(np.array([s]), np.array([out[0]]))
                s, r = int(s2[0]), int(rr[0])
                total += r
                steps += 1
            returns.append(total)
            if ep % args.log_every == args.log_every - 1 or ep == args.episodes - 1:
                recent = returns[-args.log_every :]
                log.append(
                    core.table_bytes(),
                    (cliff.N_STATES, cliff.N_ACTIONS),
                    steps,
                    source,
                    pdict,
                    visits=visits,
                    stats={
                        "reward": float(np.mean(recent)),
                        "success": float(np.mean([x > -100 for x in recent])),
                    },
                )
            if ep % 10 == 9 or ep == args.episodes - 1:
                recent = np.mean(returns[-50:])
                bar.update(job, completed=ep + 1, info=f"steps {steps}  mean return (last 50) {recent:.1f}")
    table = core.table_bytes()
    q = np.frombuffer(table, dtype=np.int8).reshape(cliff.N_STATES, cliff.N_ACTIONS)
    path = cliff.greedy_path(q)
    reached = path[-1] == cliff.GOAL
    log.close()
    dump = out_dir / "table.json"
    write_table(
        dump,
        table,
        cliff.N_STATES,
        cliff.N_ACTIONS,
        params,
        {"task": "cliff", "steps": steps, "episodes": args.episodes},
    )
    console.print(
        f"mean online return, last 100 episodes: {np.mean(returns[-100:]):.1f} "
        f"(float64 reference about -26 for SARSA, -50 for Q-learning at alpha 1/2)"
    )
    verdict = f"reaches the goal in {len(path) - 1} steps" if reached else "does not reach the goal"
    console.print(f"greedy policy: {verdict} (shortest path: 13)")
    from .tableplots import learning_curve

    curve = out_dir / "learning-curve.png"
    learning_curve(read_log(out_dir / "tables.qlog").records, curve)
    console.print(f"table written to {dump}; snapshots in {out_dir / 'tables.qlog'}; curve in {curve}")
    console.print(f"look at it: brickrl inspect {out_dir / 'tables.qlog'}")
    return 0 if reached else 1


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


def cmd_upload(args: argparse.Namespace, console: Console) -> int:
    from .protocol.client import BrickClient
    from .snapshot import load

    snap = load(args.file, args.step, args.salvage)
    bus = _bus(args)
    try:
        with BrickClient(bus, node=args.node, fd=args.fd) as brick:
            brick.upload_table(snap.table, snap.n_states, snap.n_actions)
    finally:
        bus.shutdown()
    console.print(f"{snap.label} uploaded to node {args.node}, verified and applied by the brick")
    return 0


def cmd_monitor(args: argparse.Namespace, console: Console) -> int:
    from .monitor import run
    from .protocol.client import BrickClient

    bus = _bus(args)
    try:
        with BrickClient(bus, node=args.node, fd=args.fd) as brick:
            brick.ping()
            run(brick, console, args.duration, args.dump_every, args.plain)
    finally:
        bus.shutdown()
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

    from .episodes import evaluate
    from .seeker import BraitenbergBrain, GreedyBrain, RandomBrain
    from .snapshot import load

    snap = load(args.file, args.step, args.salvage)
    if (snap.n_states, snap.n_actions) != (24, 9):
        raise ValueError(
            f"{snap.label}: a {snap.n_states}x{snap.n_actions} table is not a Tony Tank table (24x9)"
        )
    room = load_room(args.room)
    t = Table(title=f"room '{room.name}': {args.starts} seeded random starts, {room.time_limit:.0f} s limit")
    for col in ("policy", "success rate", "median time to the light"):
        t.add_column(col)
    for name, brain in [
        (snap.label, GreedyBrain(args.starts, snap.table, args.seed)),
        ("Braitenberg (crossed wiring)", BraitenbergBrain(args.starts)),
        ("random", RandomBrain(args.starts, args.seed)),
    ]:
        ev = evaluate(brain, room, args.starts, seed=args.seed)
        t.add_row(
            name, f"{ev.success_rate:.0%}", "-" if ev.median_time is None else f"{ev.median_time:.1f} s"
        )
    console.print(t)
    return 0


def _link_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--interface",
        default="brickrl-stream",
        help="python-can interface: brickrl-stream, brickrl-lnp, socketcan, ...",
    )
    p.add_argument("--channel", required=True, help="device, socket:// URL or CAN channel")
    p.add_argument("--node", type=int, default=1)
    p.add_argument("--fd", action="store_true", help="64-byte frames (byte links, CAN FD)")


def _pick_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--step", type=int, help="the log record at this training step")
    p.add_argument("--last", action="store_true", help="the last record (the default)")
    p.add_argument("--salvage", action="store_true", help="use the whole records of a damaged log")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="brickrl", description=__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True)
    t = sub.add_parser("train", help="train the light seeker in the simulator (or --task cliff)")
    t.add_argument("--task", choices=["lightroom", "cliff"], default="lightroom")
    t.add_argument("--room", default="default", help="a shipped room's name or a TOML file")
    t.add_argument(
        "--backend",
        choices=["emulator", "in-process", "mirror"],
        default="emulator",
        help="the firmware as a process over a pty, the same C in-process, or the Python mirror",
    )
    t.add_argument("--steps", type=int, default=30000, help="control steps (10 per second of robot time)")
    t.add_argument("--dump-every", type=int, default=2000, help="steps between table dumps into the log")
    t.add_argument("--eval-starts", type=int, default=200)
    t.add_argument("--algo", choices=list(ALGOS), default="qlearn")
    t.add_argument("--rounding", choices=list(ROUNDINGS), default="stochastic")
    t.add_argument("--alpha", type=float, help="default 0.45 (lightroom), 0.5 (cliff)")
    t.add_argument("--gamma", type=float, help="default 0.9 (lightroom), 1.0 (cliff)")
    t.add_argument("--epsilon", type=float, help="default 0.15 (lightroom), 0.1 (cliff)")
    t.add_argument("--episodes", type=int, default=500, help="cliff only")
    t.add_argument("--seed", type=int, default=1)
    t.add_argument("--mirror", action="store_true", help="use the Python mirror instead of the C core")
    t.add_argument("--out", default="runs", help="folder for the run's files")
    t.add_argument("--log-every", type=int, default=25, help="episodes between table snapshots")
    t.add_argument("--quiet", action="store_true")
    p = sub.add_parser("inspect", help="a table with state and action names, greedy actions, visits")
    p.add_argument("file", help=".qlog (PATH:STEP for a record), .json, .npy or .csv")
    _pick_args(p)
    p = sub.add_parser("diff", help="what changed between two tables (FILE or LOG:STEP)")
    p.add_argument("a")
    p.add_argument("b")
    p.add_argument("--salvage", action="store_true")
    p = sub.add_parser("export", help="a table to .npy, .csv or .json")
    p.add_argument("file")
    p.add_argument("out")
    _pick_args(p)
    p = sub.add_parser("plot", help="heatmap, policy and learning curve as PNG files")
    p.add_argument("file")
    p.add_argument("--out", default="plots")
    _pick_args(p)
    p = sub.add_parser("upload", help="send a table file to a brick (applied only whole and verified)")
    p.add_argument("file")
    _pick_args(p)
    _link_args(p)
    p = sub.add_parser("run", help="train on a real brick: start it, log its tables, stop it")
    _link_args(p)
    p.add_argument("--steps", type=int, default=3000)
    p.add_argument("--dump-every", type=float, default=30.0, help="seconds between table dumps")
    p.add_argument("--algo", choices=list(ALGOS), default="qlearn")
    p.add_argument("--rounding", choices=list(ROUNDINGS), default="stochastic")
    p.add_argument("--alpha", type=float, default=0.45)
    p.add_argument("--gamma", type=float, default=0.9)
    p.add_argument("--epsilon", type=float, default=0.15)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--reset", action="store_true", help="start from an empty table")
    p.add_argument("--timeout", type=float, default=2.0, help="seconds to wait for each answer")
    p.add_argument("--out", default="runs")
    p.add_argument("--quiet", action="store_true")
    p = sub.add_parser("evaluate", help="a table's greedy success rate beside random and Braitenberg")
    p.add_argument("file")
    p.add_argument("--room", default="default")
    p.add_argument("--starts", type=int, default=200)
    p.add_argument("--seed", type=int, default=1000)
    _pick_args(p)
    p = sub.add_parser("monitor", help="live view of a running brick or emulator")
    _link_args(p)
    p.add_argument("--duration", type=float, help="stop after this many seconds")
    p.add_argument("--dump-every", type=float, default=2.0, help="seconds between table dumps")
    p.add_argument("--plain", action="store_true", help="lines instead of a live screen")
    args = ap.parse_args(argv)
    console = Console()
    commands = {
        "train": train_cliff,
        "inspect": cmd_inspect,
        "diff": cmd_diff,
        "export": cmd_export,
        "plot": cmd_plot,
        "upload": cmd_upload,
        "monitor": cmd_monitor,
        "run": cmd_run,
        "evaluate": cmd_evaluate,
    }
    if args.cmd == "train":
        light = args.task == "lightroom"
        args.alpha = args.alpha if args.alpha is not None else (0.45 if light else 0.5)
        args.gamma = args.gamma if args.gamma is not None else (0.9 if light else 1.0)
        args.epsilon = args.epsilon if args.epsilon is not None else (0.15 if light else 0.1)
        if light:
            commands["train"] = train_light
        try:
            fp.alpha_byte(args.alpha), fp.epsilon_byte(args.epsilon), fp.gamma_byte(args.gamma)
        except ValueError as e:
            console.print(f"[red]error:[/] {e}")
            return 2
    try:
        return commands[args.cmd](args, console)
    except (LogError, ValueError, OSError) as e:
        print(f"brickrl {args.cmd}: {e}", file=sys.stderr)
        return 1
    except RuntimeError as e:  # ProtocolError and bus failures
        print(f"brickrl {args.cmd}: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
