"""brickrl: train learners, and look at, compare, export and upload their
tables; watch a running brick."""

from __future__ import annotations

import argparse
import sys

from rich.console import Console

from . import fixedpoint as fp
from .commands import (
    cmd_diff,
    cmd_evaluate,
    cmd_export,
    cmd_flash,
    cmd_inspect,
    cmd_monitor,
    cmd_plot,
    cmd_run,
    cmd_upload,
)
from .paths import RCX_BUILD
from .tablelog import LogError
from .tasks import TASKS
from .train_cliff import train_cliff
from .train_light import train_light

ALGOS = fp.ALGOS_BY_NAME
ROUNDINGS = fp.ROUNDINGS_BY_NAME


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
    t.add_argument(
        "--task",
        choices=[*TASKS, "lightroom", "cliff"],
        default="tony",
        help="tony: the seed's task (24 states); seeker: the improved one (72 states); lightroom = tony",
    )
    t.add_argument("--room", default="default", help="a shipped room's name or a TOML file")
    t.add_argument(
        "--backend",
        choices=["emulator", "in-process", "mirror"],
        default="emulator",
        help="the firmware as a process over a pty, the same C in-process, or the Python mirror",
    )
    t.add_argument("--steps", type=int, default=30000, help="control steps (10 per second of robot time)")
    t.add_argument(
        "--dump-every", type=int, default=500, help="steps between candidate tables (dumped into the log)"
    )
    t.add_argument(
        "--curve-seeds",
        type=int,
        default=16,
        help="other seeds trained on the vectorised mirror for the learning curve's spread (0: none)",
    )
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
    p.add_argument("file", help="a table file, or a run's table log (its last record: the kept table)")
    p.add_argument("--greedy", action="store_true", help="then act on it: no exploring, no learning")
    p.add_argument("--set-task", action="store_true", help="switch the brick to the table's task first")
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
    p.add_argument(
        "--seed", type=int, default=5000, help="start seed (5000: the test starts training reports on)"
    )
    p.add_argument("--json", action="store_true", help="the scores as JSON")
    _pick_args(p)
    p = sub.add_parser("flash", help="put brickOS (when missing) and the learner on an RCX")
    p.add_argument("file", nargs="?", default=str(RCX_BUILD / "tonyq.lx"))
    p.add_argument("--tty", help="the IR tower (default: $RCXTTY)")
    p.add_argument("--program", type=int, default=1, help="program slot 1..8")
    p.add_argument(
        "--firmware",
        choices=["auto", "always", "never"],
        default="auto",
        help="auto: download brickOS only when the brick does not answer its loader",
    )
    p.add_argument("--retries", type=int, default=3)
    p.add_argument("--slow", action="store_true", help="firmdl3's 2400-baud mode, for a weak IR link")
    p.add_argument("--run", action="store_true", help="start the program once it is on the brick")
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
        "flash": cmd_flash,
    }
    if args.cmd == "train":
        if args.task == "lightroom":
            args.task = "tony"
        light = args.task != "cliff"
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
