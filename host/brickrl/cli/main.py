"""brickrl: train learners, and look at, compare, export and upload their
tables; watch a running brick."""

from __future__ import annotations

import argparse
import signal
import sys
import textwrap
import threading

from rich.console import Console

from brickrl import __version__, stops
from brickrl.cli import args as ca
from brickrl.cli import settings
from brickrl.cli.commands import (
    cmd_diff,
    cmd_emulate,
    cmd_evaluate,
    cmd_export,
    cmd_flash,
    cmd_inspect,
    cmd_monitor,
    cmd_pair,
    cmd_plot,
    cmd_run,
    cmd_upload,
)
from brickrl.cli.limits import check_args
from brickrl.cli.pour import add_pour_parser, cmd_pour
from brickrl.core import fixedpoint as fp
from brickrl.paths import RCX_BUILD
from brickrl.tables.tablelog import LogError
from brickrl.tables.validate import one_line
from brickrl.tasks.registry import TASKS
from brickrl.training.cliff import train_cliff
from brickrl.training.light import train_light
from brickrl_sim.lightroom import room_names

ALGOS = fp.ALGOS_BY_NAME
ROUNDINGS = fp.ROUNDINGS_BY_NAME

ROOM_HELP = f"a shipped room's name ({', '.join(room_names())}) or a TOML file"


class _Help(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's default in its help, except where there is none to show."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.default in (None, False) or action.default is argparse.SUPPRESS:
            return action.help
        return super()._get_help_string(action)

    def _split_lines(self, text: str, width: int) -> list[str]:
        # a path (a default under a deep folder) stays whole, to copy and paste
        return textwrap.wrap(" ".join(text.split()), width, break_long_words=False, break_on_hyphens=False)


def _cmd(sub: argparse._SubParsersAction, name: str, what: str) -> argparse.ArgumentParser:
    return sub.add_parser(name, help=what, description=what, formatter_class=_Help)


def _link_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--interface",
        default="brickrl-stream",
        help="python-can interface: brickrl-stream, brickrl-lnp, socketcan, ...",
    )
    p.add_argument(
        "--channel",
        required=True,
        help="device, socket:// URL or CAN channel (`brickrl emulate` prints one for an emulated brick)",
    )
    p.add_argument("--node", type=ca.nonneg_int, default=1, help="the brick's node id")
    p.add_argument("--fd", action="store_true", help="64-byte frames (byte links, CAN FD)")
    _key_arg(p)


def _key_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--key-file",
        help="the brick's pairing key, 32 hex digits (default: $BRICKRL_KEY_FILE, "
        "else ~/.config/brickrl/brick.key; `brickrl pair` and `make flash` write it)",
    )


def _pick_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--step", type=ca.nonneg_int, help="the log record at this training step (else the nearest, said so)"
    )
    p.add_argument("--last", action="store_true", help="the last record (the default)")
    p.add_argument("--salvage", action="store_true", help="use the whole records of a damaged log")


def _json_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--json", action="store_true", help="one JSON document on stdout with every figure (for scripts)"
    )


def _rate_args(p: argparse.ArgumentParser, light_only: bool) -> None:
    if light_only:
        p.add_argument("--algo", choices=list(ALGOS), default="qlearn", help="the update rule")
    else:
        p.add_argument(
            "--algo",
            choices=list(ALGOS),
            help="the update rule (default sarsa for the reflex task, else qlearn)",
        )
    p.add_argument(
        "--rounding", choices=list(ROUNDINGS), default="stochastic", help="rounding of alpha * delta"
    )
    if light_only:
        p.add_argument("--alpha", type=ca.rate, default=0.45, help="learning rate, below 1")
        p.add_argument("--gamma", type=ca.rate, default=0.9, help="discount, up to 1")
        p.add_argument("--epsilon", type=ca.rate, default=0.15, help="exploration rate, below 1")
    else:
        p.add_argument("--alpha", type=ca.rate, help="learning rate, below 1 (default 0.45; cliff 0.5)")
        p.add_argument("--gamma", type=ca.rate, help="discount, up to 1 (default 0.9; cliff 1.0)")
        p.add_argument("--epsilon", type=ca.rate, help="exploration rate, below 1 (default 0.15; cliff 0.1)")


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="brickrl", description=__doc__, formatter_class=_Help)
    ap.add_argument("--version", action="version", version=f"brickrl {__version__}")
    sub = ap.add_subparsers(dest="cmd", required=True, metavar="COMMAND")
    t = _cmd(sub, "train", "train the light seeker in the simulator (or --task cliff)")
    t.add_argument(
        "--task",
        choices=[*TASKS, "lightroom", "cliff"],
        default="reflex",
        help="reflex: learned light seeking over a scripted bump escape, its rates falling on the brick "
        "(24 states, 3 learned); tony: the seed's task as the paper gives it (24 states); seeker: the "
        "first improved one (72 states); lightroom = tony",
    )
    t.add_argument("--room", default="default", help=ROOM_HELP)
    t.add_argument(
        "--backend",
        choices=["emulator", "in-process", "mirror"],
        default="emulator",
        help="the firmware as a process over a pty, the same C in-process, or the Python mirror (no C)",
    )
    t.add_argument(
        "--steps",
        type=ca.positive_int,
        default=12000,
        help="control steps (10 per second of robot time: 12,000 is 20 robot-minutes)",
    )
    t.add_argument(
        "--dump-every",
        type=ca.positive_int,
        default=500,
        help="steps between candidate tables (dumped into the log)",
    )
    t.add_argument(
        "--curve-seeds",
        type=ca.nonneg_int,
        default=16,
        help="other seeds trained on the vectorised mirror for the learning curve's spread (0: none)",
    )
    t.add_argument(
        "--eval-starts", type=ca.positive_int, default=200, help="test starts every reported figure uses"
    )
    t.add_argument(
        "--select",
        action="store_true",
        help="also keep the candidate that does best on the simulator's validation starts (model selection: "
        "a simulator's luxury, its robot time printed); default: the table the brick ends with",
    )
    _rate_args(t, light_only=False)
    t.add_argument("--episodes", type=ca.positive_int, default=500, help="episodes (cliff only)")
    t.add_argument(
        "--seed", type=ca.seed, default=1, help="the learner's PRNG seed (and the room's, unless set)"
    )
    t.add_argument(
        "--room-seed",
        type=ca.seed,
        help="the room's own seed (starts, slip, sensor noise); default: the room file's `seed`, else --seed",
    )
    t.add_argument("--mirror", action="store_true", help="cliff: the Python mirror instead of the C core")
    t.add_argument("--out", default="runs", help="folder in which the run's own folder is made")
    t.add_argument(
        "--log-every", type=ca.positive_int, default=25, help="cliff: episodes between table snapshots"
    )
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    _json_arg(t)
    p = _cmd(
        sub,
        "inspect",
        "a table with state and action names and greedy actions (visit counts when the log carries them; "
        "rows never updated marked)",
    )
    p.add_argument("file", help=".qlog (PATH:STEP for a record), .json, .npy or .csv")
    _pick_args(p)
    _json_arg(p)
    p = _cmd(sub, "diff", "what changed between two tables (FILE or LOG:STEP)")
    p.add_argument("a", help="the first table: FILE or LOG:STEP")
    p.add_argument("b", help="the second table: FILE or LOG:STEP")
    p.add_argument("--salvage", action="store_true", help="use the whole records of a damaged log")
    _json_arg(p)
    p = _cmd(sub, "export", "a table to .npy, .csv or .json")
    p.add_argument("file", help="a table file, or a table log (its last record, or --step)")
    p.add_argument(
        "out", help="the file to write, its suffix (.npy, .csv, .json) the format; - for standard output"
    )
    p.add_argument(
        "--format", choices=["npy", "csv", "json"], help="the format (default: the suffix; json to -)"
    )
    _pick_args(p)
    p = _cmd(sub, "plot", "heatmap, policy and learning curve as PNG files, named after the run")
    p.add_argument("file", help="a table file, or a table log (its last record, or --step)")
    p.add_argument("--out", default="plots", help="folder for the pictures")
    _pick_args(p)
    p = _cmd(sub, "upload", "send a table file to a brick (applied only whole and verified)")
    p.add_argument("file", help="a table file, or a run's table log (its last record: the kept table)")
    p.add_argument("--greedy", action="store_true", help="then act on it: no exploring, no learning")
    p.add_argument("--set-task", action="store_true", help="switch the brick to the table's task first")
    _pick_args(p)
    _link_args(p)
    p = _cmd(sub, "run", "train on a real brick: start it, log its tables, stop it")
    _link_args(p)
    p.add_argument("--steps", type=ca.positive_int, default=3000, help="control steps before the brick stops")
    p.add_argument("--dump-every", type=ca.positive_float, default=30.0, help="seconds between table dumps")
    _rate_args(p, light_only=True)
    p.add_argument("--seed", type=ca.seed, default=1, help="the brick's PRNG seed")
    p.add_argument("--reset", action="store_true", help="start from an empty table")
    p.add_argument(
        "--task",
        choices=list(TASKS),
        help="the task to learn (default: the one the brick has; another empties its table)",
    )
    p.add_argument("--timeout", type=ca.positive_float, default=2.0, help="seconds to wait for each answer")
    p.add_argument("--out", default="runs", help="folder in which the run's own folder is made")
    p.add_argument("--quiet", action="store_true", help="no live view")
    p = _cmd(sub, "evaluate", "a table's greedy success rate beside random and Braitenberg")
    p.add_argument("file", help="a table file, or a run's table log (its last record: the kept table)")
    p.add_argument("--room", default="default", help=ROOM_HELP)
    p.add_argument("--starts", type=ca.positive_int, default=200, help="random starts to score on")
    p.add_argument(
        "--seed", type=ca.seed, default=5000, help="start seed (5000: the test starts training reports on)"
    )
    _json_arg(p)
    _pick_args(p)
    p = _cmd(sub, "flash", "put brickOS (when missing) and the learner on an RCX")
    p.add_argument(
        "file", nargs="?", default=str(RCX_BUILD / "tonyq.lx"), help="the program (built by `make rcx`)"
    )
    p.add_argument("--tty", help="the IR tower (default: $RCXTTY)")
    p.add_argument("--program", type=int, choices=range(1, 9), default=1, help="program slot 1..8")
    p.add_argument(
        "--firmware",
        choices=["auto", "always", "never"],
        default="auto",
        help="auto: download brickOS only when the brick does not answer its loader",
    )
    p.add_argument(
        "--retries", type=ca.nonneg_int, default=3, help="tries of each IR transfer after the first"
    )
    p.add_argument("--slow", action="store_true", help="firmdl3's 2400-baud mode, for a weak IR link")
    p.add_argument("--run", action="store_true", help="start the program once it is on the brick")
    p.add_argument(
        "--any-key", action="store_true", help="download a program built without the host's pairing key"
    )
    p = _cmd(sub, "monitor", "live view of a running brick or emulator")
    _link_args(p)
    p.add_argument("--duration", type=ca.positive_float, help="stop after this many seconds")
    p.add_argument("--dump-every", type=ca.positive_float, default=2.0, help="seconds between table dumps")
    p.add_argument(
        "--plain", action="store_true", help="lines instead of a live screen (always, to a pipe or file)"
    )
    p = _cmd(sub, "emulate", "an emulated brick in the simulated room, on a pty or a TCP port, until Ctrl-C")
    p.add_argument(
        "--tcp",
        type=ca.port,
        nargs="?",
        const=7000,
        metavar="PORT",
        help="serve on this TCP port of localhost (7000 when PORT is left out; 0: any free one) "
        "instead of a pty",
    )
    p.add_argument("--room", default="default", help=ROOM_HELP)
    p.add_argument("--seed", type=ca.seed, default=1, help="the brick's and the room's seed")
    p.add_argument("--node", type=ca.nonneg_int, default=1, help="the brick's node id")
    p.add_argument("--lnp", action="store_true", help="LNP framing, as the RCX over IR (brickrl-lnp)")
    p.add_argument("--realtime", action="store_true", help="the brick's clock is the wall clock")
    p.add_argument("--store", help="keep the brick's persistent memory in this file")
    p.add_argument("--duration", type=ca.positive_float, help="stop after this many seconds")
    p.add_argument(
        "--pair-open",
        action="store_true",
        help="a hand on the brick: it shows a code and pairs with the host that types it (`brickrl pair`)",
    )
    _key_arg(p)
    p = _cmd(
        sub,
        "pair",
        "agree a new key with a brick that has a hand on it (an emulator's --pair-open), typing the "
        "code it shows; the key goes to --key-file and never over the air",
    )
    _link_args(p)
    add_pour_parser(sub)
    return ap


def _console(to_stderr: bool) -> Console:
    """Output that survives a pipe: a file or pipe gets whole lines (no
    wrapping at 80 columns, no path cut short in a table); a terminal wraps
    long lines itself, so rich never breaks them either."""
    file = sys.stderr if to_stderr else sys.stdout
    return Console(file=file, width=None if file.isatty() else 100_000, soft_wrap=True)


def main(argv: list[str] | None = None) -> int:
    if threading.current_thread() is not threading.main_thread():
        return _main(argv)
    previous = signal.signal(signal.SIGTERM, stops.on_sigterm)  # SIGTERM unwinds like Ctrl-C
    try:
        return _main(argv)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _main(argv: list[str] | None) -> int:
    ap = _parser()
    try:
        args = ap.parse_args(argv)
    except SystemExit as e:  # --help, --version (0) and usage errors (2)
        return e.code if isinstance(e.code, int) else 2
    console = _console(to_stderr=getattr(args, "json", False))
    commands = {
        "inspect": cmd_inspect,
        "diff": cmd_diff,
        "export": cmd_export,
        "plot": cmd_plot,
        "upload": cmd_upload,
        "monitor": cmd_monitor,
        "run": cmd_run,
        "evaluate": cmd_evaluate,
        "flash": cmd_flash,
        "emulate": cmd_emulate,
        "pair": cmd_pair,
        "pour": cmd_pour,
    }
    if args.cmd == "train":
        if args.task == "lightroom":
            args.task = "tony"
        light = args.task != "cliff"
        args.algo = args.algo or ("sarsa" if args.task == "reflex" else "qlearn")
        args.alpha = args.alpha if args.alpha is not None else (0.45 if light else 0.5)
        args.gamma = args.gamma if args.gamma is not None else (0.9 if light else 1.0)
        args.epsilon = args.epsilon if args.epsilon is not None else (0.15 if light else 0.1)
    if args.cmd in ("train", "run"):
        try:  # the core's own limits on the rates (alpha and epsilon below 1): usage errors
            fp.alpha_byte(args.alpha), fp.epsilon_byte(args.epsilon), fp.gamma_byte(args.gamma)
        except ValueError as e:
            print(f"brickrl {args.cmd}: error: {e}", file=sys.stderr)
            return 2
    try:
        check_args(args)  # upper bounds and bounds joining two arguments: exit 1, nothing made yet
        if args.cmd == "train":  # below the CLI, typed settings, never the Namespace
            if args.task != "cliff":
                return train_light(settings.light(args), console)
            return train_cliff(settings.cliff(args), console)
        return commands[args.cmd](args, console)
    except (LogError, ValueError, OSError) as e:
        # one line whatever the message holds (a file name with a newline in it)
        print(f"brickrl {args.cmd}: {one_line(str(e), 2000)}", file=sys.stderr)
        return 1
    except RuntimeError as e:  # ProtocolError and bus failures
        print(f"brickrl {args.cmd}: {e}", file=sys.stderr)
        return 1
    except stops.Stopped as e:
        print(f"brickrl {args.cmd}: {e.line}", file=sys.stderr)
        return e.code
    except (KeyboardInterrupt, stops.Terminated) as e:
        print(f"brickrl {args.cmd}: stopped", file=sys.stderr)
        return stops.exit_code(e)


if __name__ == "__main__":
    sys.exit(main())
