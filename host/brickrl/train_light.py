"""`brickrl train` in the light room: the Tony Tank learns to find the
light, as the real firmware in the emulator (default), the same C code
in-process, or the Python mirror; then its table is evaluated greedily
beside a random and a Braitenberg robot."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import can
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from lightroom import load_room

from . import fixedpoint as fp
from .emulator import Emulator, start_learning
from .episodes import Tracker, evaluate, train
from .protocol.client import BrickClient
from .seeker import BraitenbergBrain, CBrain, GreedyBrain, MirrorBrain, RandomBrain
from .tablelog import TableLog, read_log
from .tableplots import learning_curve
from .tony import ACTIONS, STATES


def _progress(console: Console, quiet: bool) -> Progress:
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total} steps"),
        TextColumn("{task.fields[info]}"),
        TimeElapsedColumn(),
        console=console,
        disable=quiet,
    )


def _info(tr: Tracker, light: float) -> str:
    sr = tr.recent_success()
    return f"light {light:5.1f}  episodes {tr.episodes}  success {'-' if sr is None else f'{sr:.0%}'}"


def train_light(args: argparse.Namespace, console: Console) -> int:
    room = load_room(args.room)
    params = fp.Params.from_rates(args.algo, args.rounding, args.alpha, args.gamma, args.epsilon, args.seed)
    out_dir = Path(args.out) / time.strftime(f"{room.name}-%Y%m%d-%H%M%S")
    out_dir.mkdir(parents=True, exist_ok=True)
    log_path = out_dir / "tables.qlog"
    pdict = params.as_dict()
    robot_time = args.steps * room.robot.period
    console.print(
        f"[bold]training[/] the Tony Tank in room '{room.name}' ({room.width} x {room.height} m) with "
        f"the {args.backend}: {params.describe()}; {args.steps} steps = {robot_time / 60:.1f} min of "
        "robot time"
    )
    t0 = time.monotonic()
    with TableLog(log_path) as log, _progress(console, args.quiet) as bar:
        job = bar.add_task("training", total=args.steps, info="")
        if args.backend == "emulator":
            table = _train_emulator(args, room, params, log, pdict, bar, job)
        else:
            brain = (CBrain if args.backend == "in-process" else MirrorBrain)(1, params, [args.seed])
            source = f"{args.backend}:{room.name}"

            def snap(tr: Tracker, light: float) -> None:
                bar.update(job, completed=tr.steps, info=_info(tr, light))
                if tr.steps % args.dump_every == 0 or tr.steps == args.steps:
                    log.append(
                        brain.table(0),
                        (STATES, ACTIONS),
                        tr.steps,
                        source,
                        pdict,
                        stats={"light": light, "success": tr.recent_success()},
                    )

            train(brain, room, 1, args.steps, args.seed, every=min(args.dump_every, 500), on_every=snap)
            table = brain.table(0)
    secs = time.monotonic() - t0
    console.print(f"trained {args.steps} steps in {secs:.1f} s ({args.steps / secs:,.0f} steps/s)")
    curve = out_dir / "learning-curve.png"
    learning_curve(read_log(log_path).records, curve)
    res = Table(title=f"greedy evaluation: {args.eval_starts} random starts, {room.time_limit:.0f} s limit")
    for col in ("policy", "success rate", "median time to the light"):
        res.add_column(col)
    evals = {}
    for name, brain in [
        ("learned table", GreedyBrain(args.eval_starts, table, args.seed)),
        ("Braitenberg (crossed wiring)", BraitenbergBrain(args.eval_starts)),
        ("random", RandomBrain(args.eval_starts, args.seed)),
    ]:
        ev = evaluate(brain, room, args.eval_starts, seed=1000 + args.seed)
        evals[name] = ev
        res.add_row(
            name, f"{ev.success_rate:.0%}", "-" if ev.median_time is None else f"{ev.median_time:.1f} s"
        )
    console.print(res)
    learned, brait = evals["learned table"].success_rate, evals["Braitenberg (crossed wiring)"].success_rate
    if brait:
        console.print(f"learned / Braitenberg: {learned / brait:.0%} (goal: at least 90%)")
    console.print(f"table log: {log_path}\nlearning curve: {curve}")
    console.print(f"look at the table: brickrl inspect {log_path}")
    return 0


def _train_emulator(
    args: argparse.Namespace,
    room,
    params: fp.Params,
    log: TableLog,  # type: ignore[no-untyped-def]
    pdict: dict[str, int],
    bar: Progress,
    job,
) -> bytes:  # type: ignore[no-untyped-def]
    with Emulator(room, args.steps, seed=args.seed) as emu:
        bus = can.Bus(interface="brickrl-stream", channel=emu.link)
        try:
            with BrickClient(bus, node=1, fd=True, timeout=2.0) as brick:
                brick.ping()
                start_learning(brick, params)
                next_dump = args.dump_every
                source = f"emulator:{emu.link}"
                last_steps, last_light = 0, 0.0
                while True:
                    done = emu.finished.wait(0.2)
                    tr = emu.tracker
                    n = tr.steps - last_steps
                    light = (emu.light_sum - last_light) / n if n else 0.0
                    bar.update(job, completed=tr.steps, info=_info(tr, light))
                    if tr.steps >= next_dump or done:
                        d = brick.dump_table()
                        log.append_dump(d, source, pdict, {"light": light, "success": tr.recent_success()})
                        next_dump = (d.steps // args.dump_every + 1) * args.dump_every
                        last_steps, last_light = tr.steps, emu.light_sum
                    if done:
                        return d.table
        finally:
            bus.shutdown()
