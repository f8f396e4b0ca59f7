"""Movement primitives and policy search on the simulated pouring task.

The DMP fit to the demonstrated tilt (error at the samples), the fixed-point playback against
the float form (the pouring primitive and 200 random primitives), and the rollouts each learner
needs until the true poured mass is within 1% of the 200 g target, over 16 seeds (0-15; the
learners' settings were tuned on seeds 100-115), without and with 1 g of scale noise:
goal learning (finite differences on g alone), finite differences, likelihood ratio and
reward-weighted averaging on g and all the weights.

    .venv/bin/python -m bench.pour_bench             # about half a minute; writes bench/results/pouring.md
    .venv/bin/python -m bench.pour_bench --no-write  # print only
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np

from brickrl.primitives import dmp_fixed
from brickrl.primitives.dmp import DMP, DMPConfig, fit_error
from brickrl.primitives.plots import LABELS, demo_figure, learning_figure, pour_figure
from brickrl.primitives.pour_learning import METHODS, PourLearner, PourSetup
from brickrl.primitives.pour_study import Study, study

RESULTS = Path(__file__).parent / "results"
SEEDS = list(range(16))
NOISES = [0.0, 0.001]


def random_primitive(rng: np.random.Generator) -> DMP:
    """As tests/test_dmp.py draws them: |g - y0| 0.2-2, |w| <= 500, tau 0.5-5 s, 20 kernels."""
    y0 = float(rng.uniform(-1, 1))
    g = y0 + float(rng.choice([-1, 1]) * rng.uniform(0.2, 2.0))
    return DMP(y0, g, rng.uniform(-500, 500, 20), round(float(rng.uniform(0.5, 5.0)), 2), DMPConfig(20))


def fixed_point_errors(n: int = 200) -> np.ndarray:
    rng = np.random.default_rng(2024)
    out = []
    for _ in range(n):
        d = random_primitive(rng)
        out.append(dmp_fixed.error(d, 0.01, d.tau * 1.5)[1])
    return np.array(out)


def table(studies: list[Study]) -> list[str]:
    rows = [
        "| learner | scale noise | rollouts / iteration | rollouts to within 1%: median (10-90%, worst) "
        "| seeds reaching 1% | ending within 1% | staying within 1% | final error: median (worst) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for st in studies:
        sp = st.spread
        rows.append(
            f"| {LABELS[st.method]} | {st.setup.noise * 1000:g} g | {st.rollouts_per_iteration} "
            f"| {sp.text()} "
            f"| {sp.reached} of {sp.seeds} | {sp.ends} of {sp.seeds} | {sp.stays} of {sp.seeds} "
            f"| {sp.final_err_median:.2f}% ({sp.final_err_worst:.2f}%) |"
        )
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--no-write", action="store_true", help="print only; write nothing")
    args = ap.parse_args()
    t0 = time.perf_counter()
    setup = PourSetup()
    learner = PourLearner(setup)
    rms, worst = fit_error(learner.dmp, learner.demo_t, learner.demo_y)
    fx_abs, fx_rel = dmp_fixed.error(learner.dmp, setup.dt, setup.duration)
    rnd = fixed_point_errors()
    words = len(dmp_fixed.quantise(learner.dmp, setup.dt).words())
    studies = study(setup, list(METHODS), SEEDS, NOISES)
    lines = [
        "# Movement primitives and policy search: pouring",
        "",
        "`.venv/bin/python -m bench.pour_bench` (one run; every number below is from it).",
        "",
        f"Demonstration: a {setup.demo_peak} rad tilt over {setup.demo_tau} s (minimum jerk with a hump), "
        f"pouring {learner.poured(learner.theta0)[0] * 1000:.1f} g of the 400 g; target "
        f"{setup.target * 1000:g} g, within 1% = {setup.target * 10:g} g of the true poured mass.",
        "",
        "## DMP",
        f"- fit ({setup.n_kernels} kernels, alpha_z 25, beta_z 6.25, alpha_x 2, 10 ms samples): "
        f"RMS error {rms:.2e} rad, max {worst:.2e} rad ({worst / setup.demo_peak:.2%} of the tilt)",
        f"- fixed point, the pouring primitive over {setup.duration:g} s: max {fx_abs:.2e} rad "
        f"({fx_rel:.4%} of g - y0); {words} 16-bit words stored",
        f"- fixed point, 200 random primitives (20 kernels, |g - y0| 0.2-2, |w| <= 500, tau 0.5-5 s, "
        f"played 1.5 tau): max error over |g - y0| median {np.median(rnd):.4%}, "
        f"90th percentile {np.percentile(rnd, 90):.4%}, worst {rnd.max():.4%} (the tests' bound: 0.5%)",
        "",
        f"## Learning to pour ({len(SEEDS)} seeds, {SEEDS[0]}-{SEEDS[-1]})",
        "",
        "Rollouts are counted until the reference rollout of an iteration (the current parameters) pours "
        "within 1% (true mass, not the noisy reading); 'staying' means every later reference and the "
        "last parameters are also within 1%; 'ending' counts only the last parameters. The 10-90% and "
        "median are over the seeds that got there; worst is 'never' when one did not. The target is met "
        "when every seed reaches 1% and ends within it.",
        "",
        *table(studies),
    ]
    met = [st for st in studies if st.spread.met]
    lines += [
        "",
        f"Target (every one of {len(SEEDS)} seeds reaches 1% and ends within it): met by "
        + ", ".join(sorted({f"{LABELS[s.method]} ({s.setup.noise * 1000:g} g)" for s in met}))
        + "; not met by "
        + (
            ", ".join(f"{LABELS[s.method]} ({s.setup.noise * 1000:g} g)" for s in studies if s not in met)
            or "none"
        )
        + ".",
    ]
    if not args.no_write:
        RESULTS.mkdir(exist_ok=True)
        pics = [
            demo_figure(learner, RESULTS / "pour_primitive.png"),
            learning_figure(studies, RESULTS / "pour_learning.png"),
            pour_figure(
                learner,
                {"demonstration": learner.theta0}
                | {f"{s.method}, seed 0": s.runs[0].history.theta[-1] for s in studies if s.setup.noise == 0},
                RESULTS / "pour_trace.png",
            ),
        ]
        lines += ["", "Pictures: " + ", ".join(f"`{p.name}`" for p in pics) + "."]
    lines += [
        "",
        f"{platform.python_implementation()} {platform.python_version()}, {time.perf_counter() - t0:.0f} s.",
    ]
    text = "\n".join(lines) + "\n"
    print(text)
    if not args.no_write:
        (RESULTS / "pouring.md").write_text(text)


if __name__ == "__main__":
    main()
