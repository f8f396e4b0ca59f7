"""Cliff walking with SARSA(lambda) and Watkins's Q(lambda) (the int8 trace
core, qtrace.c, through ctypes) beside the one-step rules (qcore.c), each
with its float64 reference; pictures of the learned greedy paths."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from brickrl.core import fixedpoint as fp
from brickrl.core.corelib import CCore
from brickrl.core.mirror_trace import REPLACE, SARSA_LAMBDA, WATKINS, TraceParams
from brickrl.core.tracelib import CTraceCore
from brickrl.tasks import cliff

RUNS, EPISODES, FIRST, LAST = 50, 500, 401, 500
EPS = 26  # 0.1016
CAP = 48


def _float_learner(sarsa: bool, alpha: float, lam: float, seed: int):  # type: ignore[no-untyped-def]
    from brickrl_sim.rltasks.cup import FloatQLambda

    return FloatQLambda(RUNS, alpha, 1.0, lam, EPS / 256, seed, cliff.N_STATES, cliff.N_ACTIONS, sarsa=sarsa)


def _int8_step(cores: list):  # type: ignore[no-untyped-def]
    def step(s, r, t):  # type: ignore[no-untyped-def]
        out = [c.step(int(s[i]), int(r[i]), bool(t[i])) for i, c in enumerate(cores)]
        return np.array([-1 if o is None else o[0] for o in out])

    return step


def _summary(c: cliff.Curve) -> str:
    w = c.returns[:, FIRST - 1 : LAST]
    if np.isnan(w).any():
        return "stalled"
    per_run = w.mean(axis=1)
    return f"{per_run.mean():.1f} ± {per_run.std(ddof=1) / np.sqrt(RUNS):.1f}"


def _path_picture(paths: dict[str, list[int]], out: Path) -> None:
    fig, axes = plt.subplots(2, (len(paths) + 1) // 2, figsize=(4.2 * ((len(paths) + 1) // 2), 3.4))
    for ax, (name, path) in zip(axes.flat, paths.items(), strict=False):
        ax.set_xlim(-0.5, cliff.COLS - 0.5)
        ax.set_ylim(cliff.ROWS - 0.5, -0.5)
        ax.set_xticks(range(cliff.COLS))
        ax.set_yticks(range(cliff.ROWS))
        ax.grid(True, lw=0.3)
        ax.add_patch(plt.Rectangle((0.5, cliff.ROWS - 1.5), cliff.COLS - 2, 1, color="0.55"))
        rr, cc = np.divmod(np.array(path), cliff.COLS)
        ax.plot(cc, rr, "o-", color="tab:red" if path[-1] != cliff.GOAL else "tab:blue", ms=3)
        ax.text(0, cliff.ROWS - 1, "S", ha="center", va="center")
        ax.text(cliff.COLS - 1, cliff.ROWS - 1, "G", ha="center", va="center")
        ax.set_title(name, fontsize=9)
    fig.suptitle(
        "Cliff walking: greedy path of run 1's int8 table after 500 episodes (grey: the cliff)", fontsize=10
    )
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def cliff_traces(results: Path) -> tuple[list, list[str]]:
    rows = []
    paths: dict[str, list[int]] = {}
    alpha_b = 32  # 1/8: the traces spread each error over many cells; large alphas overshoot
    for name, algo in (("SARSA", fp.SARSA), ("Q-learning", fp.QLEARN)):
        cores = [
            CCore(
                cliff.N_STATES,
                cliff.N_ACTIONS,
                fp.Params(algo, fp.ROUND_STOCHASTIC, alpha_b, fp.GAMMA_ONE, EPS, 1 + i),
            )
            for i in range(RUNS)
        ]
        c8 = cliff.run_episodes(_int8_step(cores), RUNS, EPISODES)
        ref = cliff.run_episodes(
            cliff.FloatLearner(
                RUNS, "sarsa" if algo == fp.SARSA else "qlearn", alpha_b / 256, EPS / 256, 1.0, 1
            ).step,
            RUNS,
            EPISODES,
        )
        q = np.frombuffer(cores[0].table_bytes(), dtype=np.int8).reshape(cliff.N_STATES, cliff.N_ACTIONS)
        path = cliff.greedy_path(q)
        paths[f"{name} (one-step)"] = path
        rows.append([name, "-", f"{alpha_b}/256", _summary(c8), _summary(ref), str(len(path) - 1)])
    for name, algo in (("SARSA(lambda)", SARSA_LAMBDA), ("Q(lambda), Watkins", WATKINS)):
        for lam in (64, 115):
            cores = [
                CTraceCore(
                    cliff.N_STATES,
                    cliff.N_ACTIONS,
                    CAP,
                    TraceParams(
                        algo, fp.ROUND_STOCHASTIC, alpha_b, fp.GAMMA_ONE, EPS, lam, REPLACE, 0, 1 + i
                    ),
                )
                for i in range(RUNS)
            ]
            c8 = cliff.run_episodes(_int8_step(cores), RUNS, EPISODES)
            ref = cliff.run_episodes(
                _float_learner(algo == SARSA_LAMBDA, alpha_b / 256, lam / 128, 1).step, RUNS, EPISODES
            )
            path = cliff.greedy_path(cores[0].table().astype(np.int64))
            if lam == 115:
                paths[f"{name}, lambda 0.9"] = path
            rows.append(
                [name, f"{lam / 128:.2f}", f"{alpha_b}/256", _summary(c8), _summary(ref), str(len(path) - 1)]
            )
    _path_picture(paths, results / "traces-cliff-paths.png")
    notes = [
        f"Cliff walking: {RUNS} runs (seeds 1..{RUNS}), epsilon {EPS}/256, gamma 1, stochastic rounding, "
        "replacing traces (list of 48); the mean online return of episodes 401-500 (± standard error); "
        "path length is the greedy path of run 1 (13 steps: along the edge; 15 or more: a safer row; "
        "a path that never reaches the goal is cut at 100).",
    ]
    head = ["rule", "lambda", "alpha", "int8 core", "float64", "greedy path of run 1, steps"]
    return [("Cliff walking, one-step rules and traces: mean return of episodes 401-500", head, rows)], notes
