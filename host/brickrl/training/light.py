"""`brickrl train` in the light room: the Tony Tank learns to find the
light, as the real firmware in the emulator (default), the same C code
in-process, or the Python mirror. Training dumps the table every
--dump-every steps; what it reports first is the table the brick ends
with, frozen and still learning, as a brick in a real room would have it.
Choosing a candidate on the simulator's validation starts (--select) is a
simulator's luxury: it is reported beside, with the robot time it would
cost. Every figure is measured on test starts that chose nothing, beside
the baselines; the learning curve shows held-out success against robot
minutes, with the spread across --curve-seeds other seeds."""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import can
import numpy as np
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from brickrl.brick.emulator import Emulator, start_learning
from brickrl.core import fixedpoint as fp
from brickrl.jsonout import emit, plain
from brickrl.paths import MissingBuild, host_binary
from brickrl.protocol.cbrick import lib as brick_lib
from brickrl.protocol.client import BrickClient
from brickrl.rundir import new_run_dir
from brickrl.stops import Stopped, Terminated, exit_code
from brickrl.tables.plots import selection_curve
from brickrl.tables.tablelog import TableLog
from brickrl.tasks.brains import CBrain, MirrorBrain
from brickrl.tasks.episodes import Tracker, train
from brickrl.tasks.registry import TaskSpec, task_named
from brickrl.training import evaluation as ev
from brickrl.training.selection import VALIDATION_STARTS, Choice, choose, kept_so_far
from brickrl.training.study import SeedRun, study
from brickrl_sim.lightroom import Room, load_room

# An emulated brick that stops answering (stopped, hung) ends the run within
# this many seconds of wall time, in one line.
SILENT_S = 2.0


@dataclass(frozen=True)
class LightSettings:
    """What `brickrl train` in the light room is asked to do (the CLI's
    arguments, typed: cli/settings.py fills it in; code may make one too)."""

    params: fp.Params  # the learner's bytes; params.seed is the brick's seed
    steps: int
    dump_every: int
    out: Path
    task: str = "reflex"
    room: str = "default"
    backend: str = "emulator"  # "emulator", "in-process" or "mirror"
    eval_starts: int = 200
    curve_seeds: int = 16
    quiet: bool = False
    json: bool = False
    room_seed: int | None = None  # the room's draws; None: the room file's seed, else the learner's
    select: bool = False  # also choose a candidate on the validation starts (model selection)

    @property
    def seed(self) -> int:
        return self.params.seed

    def world_seed(self, room: Room) -> int:
        """The room's seed: --room-seed, else the room file's, else the learner's."""
        for s in (self.room_seed, room.seed):
            if s is not None:
                return s
        return self.seed


def _progress(console: Console, quiet: bool) -> Progress:
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total} steps"),
        TextColumn("{task.fields[info]}"),
        TimeElapsedColumn(),
        console=console,
        disable=quiet or not console.is_terminal,  # a bar's last frame is no line for a file
    )


def _info(tr: Tracker, light: float) -> str:
    sr = tr.recent_success()
    return (
        f"light {light:5.1f}  episodes {tr.episodes}  exploring success {'-' if sr is None else f'{sr:.0%}'}"
    )


def check_backend(backend: str) -> None:
    """Fail before anything is created or printed when the C pieces the
    backend needs are not built, naming the fix and the way on without them."""
    try:
        if backend == "emulator":
            host_binary("brick_emu")
        elif backend == "in-process":
            brick_lib()
    except MissingBuild as e:
        raise MissingBuild(
            f"{e}; or `--backend mirror` trains the Python mirror of the same core, no C needed"
        ) from None


def train_light(args: LightSettings, console: Console) -> int:
    task = task_named(args.task)
    room = load_room(args.room)
    params = args.params
    if args.steps < args.dump_every:
        raise ValueError(
            f"--steps {args.steps} is shorter than --dump-every {args.dump_every}: no candidate table"
        )
    check_backend(args.backend)
    out_dir = new_run_dir(args.out, room.name)
    log_path = out_dir / "tables.qlog"
    pdict = {**params.as_dict(), "task": task.id}
    console.print(
        f"[bold]training[/] the {task.name} task in room '{room.name}' ({room.width} x {room.height} m) with "
        f"the {args.backend} (room seed {args.world_seed(room)}): {params.describe()}; {args.steps} steps = "
        f"{args.steps * room.robot.period / 60:.1f} min of robot time"
    )
    t0 = time.monotonic()
    steps: list[int] = []
    tables: list[bytes] = []
    try:
        with TableLog(log_path, create=True, wall_clock=False) as log, _progress(console, args.quiet) as bar:
            job = bar.add_task("training", total=args.steps, info="")

            def keep(table: bytes, step: int, source: str, stats: dict[str, float | None]) -> None:
                steps.append(step)
                tables.append(table)
                log.append(table, (task.n_states, task.n_actions), step, source, pdict, stats=stats)

            if args.backend == "emulator":
                _train_emulator(args, room, task, params, keep, bar, job)
            else:
                _train_in_process(args, room, task, params, keep, bar, job)
        secs = time.monotonic() - t0
        console.print(f"trained {args.steps} steps in {secs:.1f} s ({args.steps / secs:,.0f} steps/s)")
        report = _report(args, console, room, task, params, steps, tables)
    except (KeyboardInterrupt, Terminated) as e:  # every `with` above has closed what it opened
        where = f"at step {steps[-1]}" if steps else "before the first table"
        done = "while evaluating; " if len(steps) and steps[-1] == args.steps else ""
        raise Stopped(
            f"stopped {done}{where}; the log is whole ({len(steps)} tables): {log_path}", exit_code(e)
        ) from None
    chosen = report["chosen"]
    # The log's last record is the table the run hands on: the final one,
    # or with --select the chosen one; either with its test figures.
    index, kind = (chosen["index"], "chosen") if chosen else (len(tables) - 1, "final")
    with TableLog(log_path, wall_clock=False) as log:
        log.append(
            tables[index],
            (task.n_states, task.n_actions),
            steps[index],
            f"{kind}:{args.backend}:{room.name}",
            pdict,
            stats={"chosen": chosen, "test": report["test"]},
        )
    (out_dir / "evaluation.json").write_text(json.dumps(plain(report), indent=1))
    curve = out_dir / "learning-curve.png"
    selection_curve(report, curve)
    where = escape(str(log_path))
    console.print(f"table log: {where} (its last record is the {'chosen' if chosen else 'final'} table)")
    console.print(f"learning curve: {escape(str(curve))}")
    console.print(f"look at the table: brickrl inspect {where}")
    console.print(f"put it on a brick, to act on it as it is: brickrl upload {where} --channel ... --greedy")
    if args.json:
        emit(
            {
                **plain(report),
                "run_dir": out_dir,
                "log": log_path,
                "learning_curve": curve,
                "evaluation_file": out_dir / "evaluation.json",
                "room_size_m": [room.width, room.height],
                "rule": params.describe(),
                "steps_total": args.steps,
                "robot_minutes": args.steps * room.robot.period / 60,
                "train_seconds": secs,
                "steps_per_second": args.steps / secs if secs else None,
            }
        )
    return 0


def _train_in_process(  # type: ignore[no-untyped-def]
    args: LightSettings, room: Room, task: TaskSpec, params: fp.Params, keep, bar, job
) -> None:
    brain = (CBrain if args.backend == "in-process" else MirrorBrain)(1, params, [args.seed], task)
    source = f"{args.backend}:{room.name}"

    def snap(tr: Tracker, light: float) -> None:
        bar.update(job, completed=tr.steps, info=_info(tr, light))
        if tr.steps % args.dump_every == 0 or tr.steps == args.steps:
            keep(brain.table(0), tr.steps, source, {"light": light, "success": tr.recent_success()})

    # every candidate step is one of the callback's (a dump_every of 700 is called every 100)
    train(
        brain, room, 1, args.steps, args.world_seed(room), every=math.gcd(args.dump_every, 500), on_every=snap
    )


def _train_emulator(  # type: ignore[no-untyped-def]
    args: LightSettings, room: Room, task: TaskSpec, params: fp.Params, keep, bar, job
) -> None:
    # The simulator holds the brick every dump_every steps: each candidate is
    # the table of exactly that step, as on the other backends, whatever the
    # machine's speed (the brick itself runs on simulated time).
    with Emulator(room, args.steps, seed=args.world_seed(room), hold_every=args.dump_every) as emu:
        bus = can.Bus(interface="brickrl-stream", channel=emu.link)
        try:
            # a pty answers in microseconds: short waits, so that a brick gone
            # silent (stopped, hung) ends the run within SILENT_S, not a hang
            with BrickClient(
                bus, node=1, fd=True, timeout=SILENT_S / 4, key=emu.key, silent_after=SILENT_S / 2
            ) as brick:
                brick.ping()
                start_learning(brick, params, task.id)
                source = f"emulator:{room.name}"
                last_steps, last_light = 0, 0.0
                while True:
                    done = emu.finished.wait(0.01)  # the brick runs ~7,000 steps a second
                    if emu.error is not None:
                        raise RuntimeError(f"the simulator stopped at step {emu.tracker.steps}: {emu.error}")
                    if emu.proc.poll() is not None:  # died: no dump will ever come
                        raise RuntimeError(
                            f"the emulated brick exited ({emu.proc.returncode}) at step {emu.tracker.steps}"
                        )
                    quiet = time.monotonic() - emu.last_request
                    if not (done or emu.held.is_set()) and quiet > SILENT_S * 0.75:
                        raise RuntimeError(
                            f"the emulated brick went silent at step {emu.tracker.steps}: no sensor "
                            f"request for {quiet:.1f} s (stopped or hung)"
                        )
                    tr = emu.tracker
                    n = tr.steps - last_steps
                    light = (emu.light_sum - last_light) / n if n else 0.0
                    bar.update(job, completed=tr.steps, info=_info(tr, light))
                    if emu.held.is_set() or done:
                        d = brick.dump_table()
                        if d.steps != tr.steps:
                            raise RuntimeError(
                                f"a held brick dumped step {d.steps}, the simulator is at {tr.steps}"
                            )
                        keep(d.table, d.steps, source, {"light": light, "success": tr.recent_success()})
                        last_steps, last_light = tr.steps, emu.light_sum
                        if done:
                            return
                        emu.held.clear()
                        brick.control("start")
                        emu.last_request = time.monotonic()  # the watchdog counts from the start
        finally:
            bus.shutdown()


def _report(  # type: ignore[no-untyped-def]
    args: LightSettings, console: Console, room: Room, task: TaskSpec, params: fp.Params, steps, tables
) -> dict:
    q = np.array([np.frombuffer(t, dtype=np.int8) for t in tables]).reshape(-1, task.n_states, task.n_actions)
    n_test = args.eval_starts
    curve = ev.greedy_scores(q, task, room, n_test, ev.TEST_SEED)
    final = curve[-1]
    at_end = ev.rates_at(task, params, steps[-1])
    learning = ev.learning_scores(q[-1], task, at_end, room, n_test, ev.TEST_SEED)[0]
    choice = choose(q, steps, task, room) if args.select else None
    rasa = ev.tabula_rasa(task, params, room, n_test, ev.TEST_SEED)
    base = ev.baseline_scores(room, n_test, ev.TEST_SEED)
    rows = [
        (f"final table (step {steps[-1]}), frozen", final),
        ("final table, still learning", learning),
    ]
    if choice is not None:
        rows.append((f"kept table (step {choice.step}, chosen on validation), frozen", curve[choice.index]))
    rows += [
        ("tabula rasa: an empty table learning online", rasa),
        ("Braitenberg (crossed wiring)", base["Braitenberg"]),
        ("hand-written: seek the light, bump and turn", base["hand-written"]),
        ("random", base["random"]),
    ]
    t = Table(
        title=f"{n_test} test starts (seed {ev.TEST_SEED}, never used to choose), "
        f"{room.time_limit:.0f} s limit; the final table is the one the brick ends with"
    )
    fill_scores(t, rows, room)
    console.print(t)
    if at_end != params:
        console.print(f"still learning: at the rates the brick's schedule has reached, {at_end.describe()}")
    cost = selection_cost(len(steps), room, choice)
    console.print(cost["line"])
    ratios = {
        name: final.success_rate / s.success_rate if s.success_rate else None
        for name, s in (
            ("Braitenberg", base["Braitenberg"]),
            ("hand-written", base["hand-written"]),
            ("empty learner", rasa),
            ("random", base["random"]),
        )
    }
    console.print(
        "final table's success over: "
        + ", ".join(f"{k} {v:.0%}" if v is not None else f"{k} - (0%)" for k, v in ratios.items())
    )
    names = ["final", "final_learning", *(["kept"] if choice else [])]
    names += ["tabula_rasa", "braitenberg", "hand_written", "random"]
    report = {
        "room": room.name,
        "task": task.name,
        "params": params.as_dict(),
        "backend": args.backend,
        "room_seed": args.world_seed(room),
        "steps": list(steps),
        "minutes": [s * room.robot.period / 60 for s in steps],
        "curve": [s.as_dict() for s in curve],
        "kept_curve": [s.as_dict() for s in kept_so_far(choice.candidates, steps, curve)] if choice else None,
        "chosen": (
            {"index": choice.index, "step": choice.step, "validation": choice.validation.as_dict()}
            if choice
            else None
        ),
        "selection_cost": {k: v for k, v in cost.items() if k != "line"},
        "test": {name: s.as_dict() for name, s in rows},
        # the same rows under names that do not change with the step (for scripts)
        "scores": {k: s.as_dict() for k, (_, s) in zip(names, rows, strict=True)},
        "baselines": {k: v.as_dict() for k, v in base.items()},
        "final_over": ratios,
        "tabula_rasa": rasa.as_dict(),
        "test_starts": n_test,
        "test_seed": ev.TEST_SEED,
        "time_limit_s": room.time_limit,
        "candidates": len(steps),
        "band": None,
        "spread": None,
    }
    if args.curve_seeds:
        report["band"], report["spread"] = _spread(args, console, room, task, params, base, rasa)
    return report


def selection_cost(candidates: int, room: Room, choice: Choice | None) -> dict:  # type: ignore[type-arg]
    """What choosing among the candidates on validation starts costs in robot
    time: measured when the choice was made, else its bound (every run to
    the time limit). A brick in a real room would have to drive it all."""
    runs = candidates * VALIDATION_STARTS
    if choice is not None:
        secs = sum(c.mean_time * c.starts for c in choice.candidates)
        line = (
            f"model selection (--select): {candidates} candidates x {VALIDATION_STARTS} validation starts = "
            f"{runs:,} runs, {secs / 3600:.1f} robot-hours of validation in the room; a brick in a real room "
            "has no simulator to choose for it"
        )
    else:
        secs = runs * room.time_limit
        line = (
            f"no model selection: choosing among the {candidates} candidates on {VALIDATION_STARTS} "
            f"validation starts (--select) would take up to {secs / 3600:.0f} robot-hours of driving"
        )
    return {"runs": runs, "robot_hours": secs / 3600, "measured": choice is not None, "line": line}


def _spread(  # type: ignore[no-untyped-def]
    args: LightSettings, console: Console, room: Room, task: TaskSpec, params: fp.Params, base, rasa
):
    """The same training on --curve-seeds other seeds (the vectorised mirror):
    the final table frozen and still learning, with their spread."""
    seeds = list(range(args.seed + 1, args.seed + 1 + args.curve_seeds))
    console.print(f"the spread: {len(seeds)} more seeds ({seeds[0]}..{seeds[-1]}) on the vectorised mirror")
    runs = study(
        task,
        params,
        room,
        seeds,
        args.steps,
        args.dump_every,
        world_seed=args.world_seed(room),
        test_starts=args.eval_starts,
        select=args.select,
    )
    finals = np.stack([r.tables[-1] for r in runs])
    at_end = ev.rates_at(task, params, runs[0].steps[-1])
    learning = ev.learning_scores(finals, task, at_end, room, args.eval_starts, ev.TEST_SEED)
    per_seed = [_kept(r) if args.select else r.curve for r in runs]
    band = {
        "seeds": seeds,
        "steps": runs[0].steps,
        "what": "table kept so far" if args.select else "table at that step",
        "success": [[s.success_rate for s in c] for c in per_seed],
        "median_all": [[s.median_all for s in c] for c in per_seed],
        "chosen": [r.chosen.as_dict() for r in runs] if args.select else None,
    }
    final_all = ev.Spread.of([r.final.success_rate for r in runs])
    learning_all = ev.Spread.of([s.success_rate for s in learning])
    hand = base["hand-written"].success_rate
    spread = {
        "final": final_all,
        "final_learning": learning_all,
        "final_at_hand_written": sum(r.final.success_rate >= hand for r in runs),
        "final_over_empty_learner": final_all.median / rasa.success_rate if rasa.success_rate else None,
        "kept": ev.Spread.of([r.chosen.success_rate for r in runs]) if args.select else None,
        "seeds": len(runs),
    }
    console.print(
        f"across those seeds: final table {final_all.pct()}, still learning {learning_all.pct()}; "
        f"{spread['final_at_hand_written']} of {len(runs)} final tables at the hand-written controller's "
        f"{hand:.0%} or more"
        + (f"; kept table (chosen on validation) {spread['kept'].pct()}" if args.select else "")
    )
    return band, spread


def _kept(r: SeedRun) -> list[ev.Score]:
    assert r.choice is not None
    return kept_so_far(r.choice.candidates, r.steps, r.curve)


def fill_scores(t: Table, rows: list[tuple[str, ev.Score]], room: Room) -> None:
    """A table of policies and their scores (train's and evaluate's), with the
    lamp each start reached when the room has more than one."""
    lamps = len(room.lights) > 1
    for col in ("policy", "success rate", "median time (found)", "median time (all starts)"):
        t.add_column(col)
    if lamps:
        t.add_column("starts at each lamp")
    for name, s in rows:
        cells = [
            escape(name),
            f"{s.success_rate:.0%}",
            _secs(s.median_time),
            _secs(s.median_all),
        ]  # a path's "[/]"
        t.add_row(*cells, *([" / ".join(map(str, s.lamps))] if lamps else []))


def _secs(v: float | None) -> str:
    return "-" if v is None else f"{v:.1f} s"
