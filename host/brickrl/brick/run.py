"""`brickrl run`: the same training against a real brick (serial port, IR
tower, CAN adapter): the brick learns on its own; the host starts it,
watches its telemetry, and logs table dumps until it has taken the steps
asked for, or the user stops it (the log is whole up to its last record)."""

from __future__ import annotations

import queue
import time
from dataclasses import dataclass
from pathlib import Path

import can
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from brickrl.brick.keys import load_key
from brickrl.core import fixedpoint as fp
from brickrl.protocol import defs
from brickrl.protocol.client import BrickClient, ProtocolError
from brickrl.rundir import new_run_dir
from brickrl.stops import Terminated, exit_code
from brickrl.tables.tablelog import TableLog
from brickrl.tasks.registry import task_for, task_named

# Nothing heard for this long: the brick is gone (dead, hung, out of range).
# A learning brick sends Telemetry every TelemetryEverySteps steps (1 s);
# a stopped one only its Status, every StatusPeriodMs.
SILENCE_RUNNING = 1.5
SILENCE_STOPPED = 1.25 * defs.STATUS_PERIOD_MS / 1000


@dataclass(frozen=True)
class RunSettings:
    """What `brickrl run` is asked to do (cli/settings.py fills it in)."""

    params: fp.Params
    channel: str  # named in the run's source; the bus is opened by the caller
    steps: int
    dump_every: float  # seconds between table dumps
    out: Path
    node: int = 1
    fd: bool = False
    timeout: float = 2.0  # seconds to wait for each answer
    key_file: Path | None = None
    reset: bool = False
    quiet: bool = False
    task: str | None = None  # None: the task the brick has (its Pong says)


def run_brick(args: RunSettings, console: Console, bus: can.BusABC) -> int:
    params = args.params
    pdict = params.as_dict()
    source = f"brick:node{args.node}@{args.channel}"
    with BrickClient(
        bus,
        node=args.node,
        fd=args.fd,
        timeout=args.timeout,
        key=load_key(args.key_file),
        silent_after=SILENCE_STOPPED,  # a dump or a command to a brick gone silent: seconds, not 60
    ) as brick:
        pong = brick.ping()  # before anything is created: a silent brick leaves no empty run behind
        out = new_run_dir(args.out, "brick")
        log_path = out / "tables.qlog"
        with TableLog(log_path, create=True) as log:
            code = _run(args, console, brick, log, pong, params, pdict, source)
    console.print(f"look at the table: brickrl inspect {log_path}", markup=False)
    return code


def _run(args: RunSettings, console, brick, log, pong, params, pdict, source) -> int:  # type: ignore[no-untyped-def]
    """0, or the exit code of the signal (Ctrl-C, SIGTERM) that stopped it:
    the brick is stopped and its table logged either way."""
    # the brick keeps the task it has unless asked (SetParams with another empties its table)
    task = task_for(pong["n_states"], pong["n_actions"], pong.get("task"), f"node {args.node}")
    if args.task is not None and args.task != task.name:
        console.print(
            f"node {args.node}: switching from the {task.name} task to {args.task}: its table starts empty"
        )
        task = task_named(args.task)
    pdict["task"] = task.id  # the log's records name the task their tables are for
    console.print(
        f"node {args.node}: protocol {pong['protocol_version']}, firmware {pong['firmware_version']}, "
        f"table {pong['n_states']}x{pong['n_actions']} (task {task.name}"
        f"{', greedy mode' if pong['mode'] else ''})"
    )
    brick.set_params(params.algo, params.rounding, params.alpha, params.gamma, params.epsilon, task.id)
    brick.set_seed(params.seed)
    if args.reset:
        brick.control("reset_table")
    brick.control("start")
    step, rewards = 0, []
    next_dump = time.monotonic() + args.dump_every

    def dump_to_log() -> int:
        d = brick.dump_table()
        log.append_dump(d, source, pdict, {"reward": sum(rewards) / max(1, len(rewards)), "success": None})
        return d.steps

    with Progress(
        TextColumn("running"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total} steps"),
        TextColumn("{task.fields[info]}"),
        TimeElapsedColumn(),
        console=console,
        disable=args.quiet or not console.is_terminal,  # a bar's last frame is no line for a file
    ) as bar:
        job = bar.add_task("run", total=args.steps, info="")
        code, quiet_limit = 0, SILENCE_STOPPED
        try:
            while step < args.steps:
                try:
                    m = brick.telemetry.get(timeout=0.2)
                except queue.Empty:
                    m = None
                if m and m["kind"] == "Telemetry":
                    quiet_limit = brick.silent_after = SILENCE_RUNNING  # it learns: it speaks every second
                if m and m["kind"] == "Status" and not m["running"] and quiet_limit == SILENCE_RUNNING:
                    break  # stopped on the brick (its button, its own limit): the run is over
                quiet = time.monotonic() - (brick.last_heard() or 0)
                if quiet > quiet_limit:
                    raise ProtocolError(
                        f"node {args.node} went silent after step {step}: nothing heard for {quiet:.1f} s "
                        "(no telemetry, no status): out of range of the tower, switched off or hung?"
                    )
                if m and m["kind"] == "Status":
                    step = max(step, int(m["steps"]))
                    bar.update(job, completed=min(step, args.steps))
                if m and m["kind"] == "Telemetry":
                    step = int(m["step"]) + 1
                    rewards = [*rewards, int(m["reward"])][-100:]
                    bar.update(
                        job,
                        completed=min(step, args.steps),
                        info=f"reward (last 100) {sum(rewards) / len(rewards):+.2f}",
                    )
                if time.monotonic() >= next_dump:
                    dump_to_log()
                    next_dump = time.monotonic() + args.dump_every
        except (KeyboardInterrupt, Terminated) as e:
            code = exit_code(e)
    brick.silent_after = SILENCE_STOPPED
    brick.control("stop")
    last = dump_to_log()
    what = "stopped" if code else "brick stopped"
    console.print(f"{what} at step {last}; the log is whole: {log.path}", markup=False)
    return code
