"""Cliff walking: float64 reference beside the int8 core (via the vectorised
mirror, checked against the C core itself in the same run)."""

from __future__ import annotations

import numpy as np

from brickrl.core import fixedpoint as fp
from brickrl.core.corelib import CCore
from brickrl.core.mirror_vec import VecQCore
from brickrl.tasks.cliff import N_ACTIONS, N_STATES, Curve, FloatLearner, run_episodes

RUNS, EPISODES, FIRST, LAST = 50, 500, 401, 500
EPS_BYTE = fp.epsilon_byte(0.1)  # 26/256 = 0.1016
ALPHAS = [("1/2", 128), ("0.45", 115), ("1/8", 32)]
ALGOS = [("sarsa", fp.SARSA), ("qlearn", fp.QLEARN)]
STALL_STEPS = 40_000  # half-up never finishes; stop it here


def summary(c: Curve) -> tuple[float, float, float]:
    """(mean, standard error over runs, share of episodes 401-500 completed)."""
    window = c.returns[:, FIRST - 1 : LAST]
    done = ~np.isnan(window)
    per_run = np.nanmean(np.where(done, window, np.nan), axis=1) if done.any() else np.full(RUNS, np.nan)
    if not done.all():
        return float("nan"), float("nan"), float(done.mean())
    return float(per_run.mean()), float(per_run.std(ddof=1) / np.sqrt(RUNS)), 1.0


def diagnosis(c: Curve) -> str:
    """Median return (the usual path) and share of episodes with a fall."""
    w = c.returns[:, FIRST - 1 : LAST]
    if np.isnan(w).any():
        return "-"
    return f"median {np.median(w):.0f}, falls {np.mean(w <= -100):.1%}"


def int8_curve(algo: int, rounding: int, alpha: int, seed0: int = 1) -> Curve:
    v = VecQCore(
        RUNS, N_STATES, N_ACTIONS, algo, rounding, alpha, fp.GAMMA_ONE, EPS_BYTE, np.arange(RUNS) + seed0
    )
    return run_episodes(lambda s, r, t: v.step(s, r, t)[0], RUNS, EPISODES, max_steps=STALL_STEPS)


def c_core_curve(algo: int, rounding: int, alpha: int, seed0: int = 1) -> Curve:
    cores = [
        CCore(N_STATES, N_ACTIONS, fp.Params(algo, rounding, alpha, fp.GAMMA_ONE, EPS_BYTE, seed0 + i))
        for i in range(RUNS)
    ]

    def step(s, r, t):  # type: ignore[no-untyped-def]
        out = [c.step(int(s[i]), int(r[i]), bool(t[i])) for i, c in enumerate(cores)]
        return np.array([-1 if o is None else o[0] for o in out])

    return run_episodes(step, RUNS, EPISODES)


def fmt(m: tuple[float, float, float]) -> str:
    mean, se, done = m
    if done < 1.0:
        return f"stalled ({done:.0%} of episodes done)"
    return f"{mean:.1f} ± {se:.1f}"


def cliff_rows() -> tuple[list[list[str]], list[str], list[list[str]]]:
    rows, notes, diag = [], [], []
    book = {"sarsa": -25.0, "qlearn": -50.0}
    for name, algo in ALGOS:
        for alabel, abyte in ALPHAS:
            ref_curve = run_episodes(FloatLearner(RUNS, name, abyte / 256, 0.1, 1.0, 1).step, RUNS, EPISODES)
            curves = [
                int8_curve(algo, rnd, abyte)
                for rnd in (fp.ROUND_STOCHASTIC, fp.ROUND_FLOOR, fp.ROUND_HALF_UP)
            ]
            ref, cells = summary(ref_curve), [summary(c) for c in curves]
            diag.append([name, alabel, diagnosis(ref_curve), diagnosis(curves[0]), diagnosis(curves[1])])
            gap = cells[0][0] - ref[0]
            if abyte in (128, 115):
                met = abs(gap) <= 3.0
                notes.append(
                    f"{name} alpha {alabel}: int8 (stochastic) within 3 of float64: "
                    f"{'met' if met else 'MISSED'} ({gap:+.1f}); floor {cells[1][0] - ref[0]:+.1f}"
                )
            if abyte == 128:
                notes.append(f"{name} float64 at 1/2: {ref[0]:.1f} (the book: about {book[name]:.0f})")
            rows.append(
                [
                    name,
                    f"{alabel} ({abyte}/256)",
                    fmt(ref),
                    fmt(cells[0]),
                    f"{gap:+.1f}",
                    fmt(cells[1]),
                    f"{cells[1][0] - ref[0]:+.1f}",
                    fmt(cells[2]),
                ]
            )
    vec = int8_curve(fp.QLEARN, fp.ROUND_STOCHASTIC, 115)
    c = c_core_curve(fp.QLEARN, fp.ROUND_STOCHASTIC, 115)
    same = np.array_equal(vec.returns, c.returns)
    notes.append(
        f"C core through libqcore.so, qlearn 0.45 stochastic, 50 runs: per-episode returns "
        f"{'identical to' if same else 'DIFFERENT FROM'} the vectorised mirror's."
    )
    if not same:
        raise SystemExit("the C core and the mirror disagree: " + notes[-1])
    return rows, notes, diag
