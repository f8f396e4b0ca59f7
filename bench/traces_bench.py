"""`make bench` part: the lecture's other learners on their classic tasks,
the int8 core (firmware/core/qtrace.c, qvalue.c) beside a float64
reference. Writes bench/results/traces.md and its pictures
(bench/results/traces-*.png). `python -m bench.traces_bench walk5 walk19`
runs some parts only (the file then holds those)."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from rich.console import Console

from brickrl.core import fixedpoint as fp
from brickrl.core.mirror_trace import MC, TD0, TD_LAMBDA, ValueParams
from brickrl.core.tracelib import random_walk
from brickrl.paths import ARM_BUILD, RCX_BUILD

try:
    from brickrl_sim.rltasks import walk as rw
except ModuleNotFoundError:  # an editable install maps the packages it found when installed
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "sim"))
    from brickrl_sim.rltasks import walk as rw

from .core_bench import write

RESULTS = Path(__file__).parent / "results"
RUNS = 100
WALK_SHIFT = 6  # reward 1 = 64 LSB: the walk's values 0..1 (or -1..1) in 64ths
ONE = 1 << WALK_SHIFT


def _byte(x: float, one: int = 256) -> int:
    return max(0, min(255, round(x * one)))


def _int8_walk(walk: rw.Walk, algo: int, alpha: int, lam: int, episodes: int, run: int) -> np.ndarray:
    """Values (episodes + 1, n) in reward units, the first row the start."""
    p = ValueParams(algo, fp.ROUND_STOCHASTIC, alpha, fp.GAMMA_ONE, lam, 0, WALK_SHIFT, 1 + run)
    v = random_walk(
        p, walk.n, round(walk.v0 * ONE), round(walk.r_left), round(walk.r_right), episodes, 1000 + run
    )
    start = np.full((1, walk.n), round(walk.v0 * ONE))
    return np.vstack([start, v]).astype(np.float64) / ONE


def walk5() -> tuple[list, list[str]]:
    """Sutton and Barto's Figure 6.2 (Example 6.2), int8 beside float64."""
    w, eps_n = rw.WALK5, 100
    truth = w.true_values()
    cfgs = [("TD(0)", TD0, a) for a in (0.05, 0.1, 0.15)] + [("MC", MC, a) for a in (0.01, 0.02, 0.03, 0.04)]
    curves_i = {}
    curves_f = {}
    for name, algo, a in cfgs:
        ri = np.zeros(eps_n + 1)
        rf = np.zeros(eps_n + 1)
        for run in range(RUNS):
            ri += rw.rms(_int8_walk(w, algo, _byte(a), 0, eps_n, run), truth)
            eps = rw.episodes(w, eps_n, 1000 + run)
            vf = rw.td_lambda(w, eps, np.array([a]), np.array([0.0]), monte_carlo=algo == MC)[:, 0]
            rf += rw.rms(np.vstack([np.full((1, w.n), w.v0), vf]), truth)
        curves_i[(name, a)] = ri / RUNS
        curves_f[(name, a)] = rf / RUNS
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.6))
    ax = axes[0]
    sample = _int8_walk(w, TD0, _byte(0.1), 0, 100, 0)
    eps = rw.episodes(w, 100, 1000)
    vf = np.vstack([np.full((1, w.n), w.v0), rw.td_lambda(w, eps, np.array([0.1]), np.array([0.0]))[:, 0]])
    xs = np.arange(1, 6)
    for k, c in zip((0, 1, 10, 100), ("0.75", "tab:orange", "tab:green", "tab:blue"), strict=True):
        ax.plot(xs, sample[k], "o-", color=c, label=f"int8, {k} episodes")
        ax.plot(xs, vf[k], "x--", color=c, alpha=0.7, label=f"float64, {k}")
    ax.plot(xs, truth, "k-", lw=2, label="true values")
    ax.set_xticks(xs, list("ABCDE"))
    ax.set_title("TD(0), alpha 0.1: estimates of one run")
    ax.legend(fontsize=7, ncol=2)
    for ax, curves, label in ((axes[1], curves_i, "int8 core"), (axes[2], curves_f, "float64")):
        for (name, a), c in curves.items():
            ax.plot(
                c,
                color="tab:blue" if name == "TD(0)" else "tab:red",
                alpha=0.4 + a * (4 if name == "TD(0)" else 15),
                label=f"{name} alpha {a}",
            )
        ax.set_title(f"RMS error over states, {RUNS} runs: {label}")
        ax.set_xlabel("episodes")
        ax.set_ylim(0, 0.26)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(RESULTS / "traces-walk5.png", dpi=110)
    plt.close(fig)
    rows = []
    for (name, a), ci in curves_i.items():
        cf = curves_f[(name, a)]
        rows.append(
            [
                name,
                f"{a} ({_byte(a)}/256)",
                f"{ci[1:].mean():.3f}",
                f"{cf[1:].mean():.3f}",
                f"{ci[100]:.3f}",
                f"{cf[100]:.3f}",
            ]
        )
    td_best = min(c[100] for (n, _), c in curves_i.items() if n == "TD(0)")
    mc_best = min(c[100] for (n, _), c in curves_i.items() if n == "MC")
    notes = [
        f"Random walk, 5 states: {RUNS} runs, the same walks for int8 and float64 (xorshift32 from seed "
        "1000 + run); int8 values in 1/64 (reward shift 6), stochastic rounding, alpha the byte over 256 "
        "nearest the book's (float64 uses the book's own).",
        f"TD below MC as in the book: best TD(0) at episode 100 {td_best:.3f} against best MC "
        f"{mc_best:.3f} (int8).",
    ]
    return [
        (
            "Random walk, 5 states (Sutton and Barto, Example 6.2): RMS error averaged over states and runs",
            [
                "rule",
                "alpha",
                "int8, mean over episodes 1-100",
                "float64, same",
                "int8 at 100",
                "float64 at 100",
            ],
            rows,
        )
    ], notes


LAMBDAS = (0.0, 0.4, 0.8, 0.9, 0.95, 0.975, 0.99, 1.0)
ALPHAS19 = (0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.99)


def walk19() -> tuple[list, list[str]]:
    """The shape of Sutton and Barto's Figure 12.6 (2nd ed.): online TD(lambda),
    accumulating traces, RMS error over the first 10 episodes, across lambda
    and alpha. (Figure 12.3 is another method on the same walk, the offline
    lambda-return algorithm, which is not implemented here.)"""
    w, eps_n = rw.WALK19, 10
    truth = w.true_values()
    grid_i = np.zeros((len(LAMBDAS), len(ALPHAS19)))
    grid_f = np.zeros_like(grid_i)
    al = np.array([a for _ in LAMBDAS for a in ALPHAS19])
    la = np.array([lam for lam in LAMBDAS for _ in ALPHAS19])
    for run in range(RUNS):
        eps = rw.episodes(w, eps_n, 1000 + run)
        with np.errstate(over="ignore", invalid="ignore"):  # large alpha and lambda diverge in float64
            vf = rw.td_lambda(w, eps, al, la)  # (episodes, pairs, n)
            err = rw.rms(vf, truth).mean(axis=0).reshape(grid_f.shape)
        grid_f += np.nan_to_num(err, nan=np.inf, posinf=np.inf)
        for i, lam in enumerate(LAMBDAS):
            for j, a in enumerate(ALPHAS19):
                v = _int8_walk(w, TD_LAMBDA, _byte(a), _byte(lam, 128), eps_n, run)[1:]
                grid_i[i, j] += rw.rms(v, truth).mean()
    grid_i /= RUNS
    grid_f /= RUNS
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6), sharey=True)
    for ax, g, label in ((axes[0], grid_i, "int8 core"), (axes[1], grid_f, "float64")):
        for i, lam in enumerate(LAMBDAS):
            ax.plot(ALPHAS19, np.minimum(g[i], 0.55), "o-", ms=3, label=f"lambda {lam}")
        ax.set_title(f"TD(lambda), 19 states, first 10 episodes, {RUNS} runs: {label}")
        ax.set_xlabel("alpha")
        ax.set_ylim(0.2, 0.56)
        ax.legend(fontsize=7)
    axes[0].set_ylabel("RMS error (clipped at 0.55)")
    fig.tight_layout()
    fig.savefig(RESULTS / "traces-walk19.png", dpi=110)
    plt.close(fig)
    rows = []
    for i, lam in enumerate(LAMBDAS):
        ji, jf = int(grid_i[i].argmin()), int(grid_f[i].argmin())
        rows.append(
            [
                f"{lam} ({_byte(lam, 128)}/128)",
                f"{grid_i[i, ji]:.3f} at {ALPHAS19[ji]}",
                f"{grid_f[i, jf]:.3f} at {ALPHAS19[jf]}",
            ]
        )
    best_i = LAMBDAS[int(grid_i.min(axis=1).argmin())]
    best_f = LAMBDAS[int(grid_f.min(axis=1).argmin())]
    notes = [
        f"Random walk, 19 states: best lambda {best_i} (int8) and {best_f} (float64), strictly between 0 "
        f"and 1: {'yes' if 0 < best_i < 1 and 0 < best_f < 1 else 'NO'}. Rewards -1 and +1 (64 LSB), "
        "values from 0, accumulating traces (int8 traces saturate at 3.98), stochastic rounding, online "
        "updates; the int8 values saturate at +-2 instead of diverging at large alpha and lambda.",
    ]
    return [
        (
            "Random walk, 19 states, online TD(lambda) (the shape of Sutton and Barto's Figure 12.6; "
            "their Figure 12.3 is the offline lambda-return): best RMS error over the first 10 episodes, "
            "by lambda",
            ["lambda", "int8: best RMS at alpha", "float64: best RMS at alpha"],
            rows,
        )
    ], notes


def _size(tool: str, obj: Path) -> list[str]:
    out = subprocess.run([tool, str(obj)], capture_output=True, text=True, check=True).stdout
    return out.splitlines()[1].split()[:3]


def sizes() -> tuple[list, list[str]]:
    rows = [
        [
            "rcx learner core (firmware/core, linked by the Tony program)",
            *_size("h8300-hms-size", RCX_BUILD / "core.o"),
        ],
        ["rcx Tony Tank program (tonyq)", *_size("h8300-hms-size", RCX_BUILD / "tonyq.dc1")],
        ["rcx qtrace + qvalue", *_size("h8300-hms-size", RCX_BUILD / "traces.o")],
        ["rcx qtrace alone", *_size("h8300-hms-size", RCX_BUILD / "core" / "qtrace.o")],
        ["rcx Tony Tank with Q(lambda) program (tonyql)", *_size("h8300-hms-size", RCX_BUILD / "tonyql.dc1")],
        ["arm qtrace + qvalue", *_size("arm-none-eabi-size", ARM_BUILD / "traces.o")],
    ]
    return [
        ("Code and RAM (bytes; make firmware prints the same)", ["part", "text", "data", "bss"], rows)
    ], []


def cliff_part() -> tuple[list, list[str]]:
    from .traces_cliff import cliff_traces

    return cliff_traces(RESULTS)


def tony_part() -> tuple[list, list[str]]:
    from .traces_tony import tony_traces

    return tony_traces()


def cup_part() -> tuple[list, list[str]]:
    from .traces_cup import cup_traces

    return cup_traces(RESULTS)


PARTS = {
    "sizes": sizes,
    "walk5": walk5,
    "walk19": walk19,
    "cliff": cliff_part,
    "cup": cup_part,
    "tony": tony_part,
}


def main() -> None:
    """Runs the parts asked for (all by default); each part's tables are kept
    in results/traces-parts/, and traces.md is written from every part kept,
    so one part can be measured again alone."""
    console = Console()
    store = RESULTS / "traces-parts"
    store.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    for part in sys.argv[1:] or list(PARTS):
        s, n = PARTS[part]()
        (store / f"{part}.json").write_text(json.dumps({"sections": s, "notes": n}, indent=1))
    sections: list = []
    notes: list[str] = []
    for part in PARTS:
        f = store / f"{part}.json"
        if f.exists():
            kept = json.loads(f.read_text())
            sections += [tuple(x) for x in kept["sections"]]
            notes += kept["notes"]
    notes.append(
        "This file joins each part's last run (bench/results/traces-parts/); the time above is the last "
        "invocation's, which ran: " + ", ".join(sys.argv[1:] or list(PARTS)) + "."
    )
    write(
        console,
        "traces.md",
        "Traces benchmark: Monte Carlo, TD, TD(lambda), SARSA(lambda), Q(lambda)",
        sections,
        notes,
        t0,
    )


if __name__ == "__main__":
    main()
