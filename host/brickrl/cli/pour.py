"""`brickrl pour`: learn to pour a target amount in the simulated pouring task (sim/pouring).

A DMP is fitted to a demonstrated tilt, then improved by policy search on the scale's reading,
for several seeds and each learner asked for, with and without scale noise. Simulated time only.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from brickrl.jsonout import emit, plain
from brickrl.primitives import dmp as dmpmod
from brickrl.primitives import dmp_fixed
from brickrl.primitives.plots import LABELS, demo_figure, learning_figure, pour_figure
from brickrl.primitives.pour_learning import METHODS, PourLearner, PourSetup
from brickrl.primitives.pour_study import study
from brickrl.rundir import new_run_dir


def _floats(text: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"{text!r}: comma-separated numbers") from e


def _methods(text: str) -> list[str]:
    names = [v.strip() for v in text.split(",") if v.strip()]
    bad = [n for n in names if n not in METHODS]
    if bad or not names:
        raise argparse.ArgumentTypeError(f"methods from {', '.join(METHODS)}, got {text!r}")
    return names


def add_pour_parser(sub: Any) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "pour",
        help="learn to pour a target amount: a DMP from a demonstration, then policy search (simulated)",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
        description=__doc__,
    )
    p.add_argument(
        "--methods",
        type=_methods,
        default="goal,fd,lr,rw",
        help="learners, comma-separated: goal (finite differences on the goal only), fd (finite "
        "differences on goal and weights), lr (likelihood ratio), rw (reward-weighted)",
    )
    p.add_argument("--seeds", type=int, default=16, help="seeds per learner and noise level")
    p.add_argument("--first-seed", type=int, default=0, help="the first seed; the rest follow it")
    p.add_argument("--noise", type=_floats, default="0,1", help="scale noise levels to run, grams (1 sigma)")
    p.add_argument("--target", type=float, default=200.0, help="grams to pour, of the 400 g in the container")
    p.add_argument("--kernels", type=int, default=10, help="DMP kernels")
    p.add_argument("--out", default="runs", help="folder in which the run's own folder is made")
    p.add_argument("--json", action="store_true", help="one JSON document on stdout with every figure")
    return p


def cmd_pour(args: argparse.Namespace, console: Console) -> int:
    if args.seeds < 1 or args.kernels < 2 or not 0 < args.target < 400:
        raise ValueError("need --seeds >= 1, --kernels >= 2 and 0 < --target < 400")
    methods = args.methods if isinstance(args.methods, list) else _methods(args.methods)
    noises = args.noise if isinstance(args.noise, list) else _floats(args.noise)
    setup = PourSetup(target=args.target / 1000, n_kernels=args.kernels)
    learner = PourLearner(setup)
    rms, worst = dmpmod.fit_error(learner.dmp, learner.demo_t, learner.demo_y)
    fx_abs, fx_rel = dmp_fixed.error(learner.dmp, setup.dt, setup.duration)
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    studies = study(setup, methods, seeds, [n / 1000 for n in noises])

    out = new_run_dir(args.out, "pour")
    pics = [demo_figure(learner, out / "primitive.png"), learning_figure(studies, out / "learning.png")]
    thetas = {"demonstration": learner.theta0}
    for st in studies:
        thetas.setdefault(f"{st.method}, seed {seeds[0]}", st.runs[0].history.theta[-1])
    pics.append(pour_figure(learner, thetas, out / "pour.png"))

    doc = {
        "target_g": args.target,
        "demonstration_poured_g": float(learner.poured(learner.theta0)[0]) * 1000,
        "fit_rms_rad": rms,
        "fit_max_rad": worst,
        "fixed_point_max_rad": fx_abs,
        "fixed_point_max_of_amplitude": fx_rel,
        "seeds": seeds,
        "results": [
            {
                "method": st.method,
                "noise_g": st.setup.noise * 1000,
                "rollouts_per_iteration": st.rollouts_per_iteration,
                "spread": st.spread,
                "rollouts_to_within_1pct": [r.rollouts_to_within for r in st.runs],
                "final_poured_g": [r.final_poured * 1000 for r in st.runs],
            }
            for st in studies
        ],
        "out": out,
        "pictures": pics,
    }
    (out / "results.json").write_text(json.dumps(plain(doc), indent=1) + "\n")
    if args.json:
        emit(doc)
        return 0
    console.print(
        f"demonstration pours {doc['demonstration_poured_g']:.1f} g; DMP fit error rms {rms:.2e} rad, "
        f"max {worst:.2e} rad; fixed-point playback within {fx_abs:.2e} rad ({fx_rel:.3%} of g - y0)"
    )
    tab = Table(title=f"rollouts until the true pour is within 1% of {args.target:g} g ({len(seeds)} seeds)")
    for col in (
        "learner",
        "noise (g)",
        "rollouts: median (10-90%, worst)",
        "reached",
        "ended",
        "stayed",
        "final error",
    ):
        tab.add_column(col)
    for st in studies:
        sp = st.spread
        tab.add_row(
            LABELS.get(st.method, st.method),
            f"{st.setup.noise * 1000:g}",
            sp.text(),
            f"{sp.reached}/{sp.seeds}",
            f"{sp.ends}/{sp.seeds}",
            f"{sp.stays}/{sp.seeds}",
            f"{sp.final_err_median:.2f}% (worst {sp.final_err_worst:.2f}%)",
        )
    console.print(tab)
    console.print(f"written to {out}: {', '.join(Path(p).name for p in pics)}, results.json")
    return 0
