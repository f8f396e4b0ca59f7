"""`brickrl train --task cliff`: cliff walking (Sutton and Barto, Example
6.6), learned by the real C core or the mirror; snapshots into a table log."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from brickrl.core import fixedpoint as fp
from brickrl.core.corelib import CCore
from brickrl.core.mirror import QCore
from brickrl.paths import MissingBuild
from brickrl.rundir import new_run_dir
from brickrl.tables.tablefile import write_table
from brickrl.tables.tablelog import TableLog, read_log
from brickrl.tasks import cliff


@dataclass(frozen=True)
class CliffSettings:
    """What `brickrl train --task cliff` is asked to do (cli/settings.py)."""

    params: fp.Params
    episodes: int
    out: Path
    log_every: int = 25
    mirror: bool = False  # the Python mirror instead of the C core
    quiet: bool = False


def train_cliff(args: CliffSettings, console: Console) -> int:
    """Cliff walking, learned by the real C core (or the mirror with --mirror)."""
    params = args.params
    try:
        core = (QCore if args.mirror else CCore)(cliff.N_STATES, cliff.N_ACTIONS, params)
    except MissingBuild as e:
        raise MissingBuild(f"{e}; or `--mirror` learns with the Python mirror, no C needed") from None
    console.print(
        f"[bold]training[/] on cliff walking (4x12) with the "
        f"{'Python mirror' if args.mirror else 'C core'}: {params.describe()}"
    )
    returns: list[int] = []
    steps = 0
    out_dir = new_run_dir(args.out, "cliff")
    log = TableLog(out_dir / "tables.qlog", create=True)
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
        disable=args.quiet or not console.is_terminal,  # a bar's last frame is no line for a file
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
    from brickrl.tables.plots import training_record

    curve = out_dir / "learning-curve.png"
    # the cliff's learning curve is its online return, as the book draws it
    training_record(read_log(out_dir / "tables.qlog").records, curve, title=f"{out_dir.name}, cliff walking")
    # paths are printed as they are: "[/]" in --out is no markup
    made = f"table written to {dump}; snapshots in {out_dir / 'tables.qlog'}; curve in {curve}"
    console.print(made, markup=False)
    console.print(f"look at it: brickrl inspect {out_dir / 'tables.qlog'}", markup=False)
    return 0 if reached else 1
