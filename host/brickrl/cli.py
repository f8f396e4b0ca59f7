"""The one command line: `brickrl train`, more as the project grows."""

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

ALGOS = {"qlearn": fp.QLEARN, "sarsa": fp.SARSA, "seed": fp.SEED}
ROUNDINGS = {"stochastic": fp.ROUND_STOCHASTIC, "floor": fp.ROUND_FLOOR, "half-up": fp.ROUND_HALF_UP}


def train_cliff(args: argparse.Namespace, console: Console) -> int:
    """Built-in task until the light-room simulator lands: cliff walking,
    learned by the real C core (or the mirror with --mirror)."""
    params = fp.Params(ALGOS[args.algo], ROUNDINGS[args.rounding], fp.alpha_byte(args.alpha),
                       fp.gamma_byte(args.gamma), fp.epsilon_byte(args.epsilon), args.seed)
    core = (QCore if args.mirror else CCore)(cliff.N_STATES, cliff.N_ACTIONS, params)
    console.print(f"[bold]training[/] on cliff walking (4x12) with the "
                  f"{'Python mirror' if args.mirror else 'C core'}: {params.describe()}")
    returns: list[int] = []
    steps = 0
    with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
                  TextColumn("{task.fields[info]}"), TimeElapsedColumn(), console=console,
                  disable=not console.is_terminal and args.quiet) as bar:
        job = bar.add_task("episodes", total=args.episodes, info="")
        for ep in range(args.episodes):
            s, r, total = cliff.START, 0, 0
            core.episode_start()
            while True:
                out = core.step(s, r, s == cliff.GOAL)
                if out is None:
                    break
                s2, rr = cliff.move(np.array([s]), np.array([out[0]]))
                s, r = int(s2[0]), int(rr[0])
                total += r
                steps += 1
            returns.append(total)
            if ep % 10 == 9 or ep == args.episodes - 1:
                recent = np.mean(returns[-50:])
                bar.update(job, completed=ep + 1, info=f"steps {steps}  mean return (last 50) {recent:.1f}")
    table = core.table_bytes()
    q = np.frombuffer(table, dtype=np.int8).reshape(cliff.N_STATES, cliff.N_ACTIONS)
    path = cliff.greedy_path(q)
    reached = path[-1] == cliff.GOAL
    out_dir = Path(args.out) / time.strftime("cliff-%Y%m%d-%H%M%S")
    out_dir.mkdir(parents=True, exist_ok=True)
    dump = out_dir / "table.json"
    write_table(dump, table, cliff.N_STATES, cliff.N_ACTIONS, params,
                {"task": "cliff", "steps": steps, "episodes": args.episodes})
    console.print(f"mean online return, last 100 episodes: {np.mean(returns[-100:]):.1f} "
                  f"(float64 reference about -26 for SARSA, -50 for Q-learning at alpha 1/2)")
    verdict = f"reaches the goal in {len(path) - 1} steps" if reached else "does not reach the goal"
    console.print(f"greedy policy: {verdict} (shortest path: 13)")
    console.print(f"table written to {dump}")
    return 0 if reached else 1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="brickrl", description=__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True)
    t = sub.add_parser("train", help="train a learner (built-in task: cliff walking)")
    t.add_argument("--task", choices=["cliff"], default="cliff")
    t.add_argument("--algo", choices=list(ALGOS), default="qlearn")
    t.add_argument("--rounding", choices=list(ROUNDINGS), default="stochastic")
    t.add_argument("--alpha", type=float, default=0.5)
    t.add_argument("--gamma", type=float, default=1.0)
    t.add_argument("--epsilon", type=float, default=0.1)
    t.add_argument("--episodes", type=int, default=500)
    t.add_argument("--seed", type=int, default=1)
    t.add_argument("--mirror", action="store_true", help="use the Python mirror instead of the C core")
    t.add_argument("--out", default="runs", help="folder for the run's files")
    t.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    console = Console()
    try:
        return train_cliff(args, console)
    except (ValueError, FileNotFoundError) as e:
        console.print(f"[red]error:[/] {e}")
        return 2


if __name__ == "__main__":
    sys.exit(main())
