"""Ball in a cup (sim/rltasks/cup.py) learned with Watkins's Q(lambda), the
lecture's alpha 0.4, gamma 0.99, lambda 0.9: the int8 trace core (C,
through ctypes, one learner per seed) beside float64, 16 seeds each."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from brickrl import fixedpoint as fp
from brickrl.mirror_trace import REPLACE, WATKINS, TraceParams
from brickrl.tracelib import CTraceCore
from rltasks import cup

SEEDS = 16
EPISODES = 3000
EPS = 0.01
EPS_BYTE = 3  # 0.0117
REWARD_UNITS = 8  # the core gets the lecture's reward x 8 as int16 ...
SHIFT = -6  # ... times 2^-6: 1 LSB = 8 reward units, +1000 = 125 LSB, -500 = -62.5 LSB
CAP = 64
CFG = cup.CupConfig()


def int8_params(seed: int) -> TraceParams:
    # alpha 102/256 = 0.398, gamma 127/128 = 0.992, lambda 115/128 = 0.898
    return TraceParams(WATKINS, fp.ROUND_STOCHASTIC, 102, 127, EPS_BYTE, 115, REPLACE, SHIFT, seed)


class Int8Runs:
    def __init__(self, seeds: list[int]) -> None:
        self.cores = [CTraceCore(cup.N_STATES, cup.N_ACTIONS, CAP, int8_params(s)) for s in seeds]

    def step(self, s, r, term):  # type: ignore[no-untyped-def]
        rr = np.clip(np.rint(r * REWARD_UNITS), -32768, 32767).astype(np.int64)
        out = [c.step(int(s[i]), int(rr[i]), bool(term[i])) for i, c in enumerate(self.cores)]
        return np.array([-1 if o is None else o[0] for o in out], dtype=np.int64)

    def episode_start(self, which) -> None:  # type: ignore[no-untyped-def]
        for i in np.flatnonzero(which):
            self.cores[i].episode_start()


def greedy_swing(q: np.ndarray, seed: int = 99) -> dict[str, np.ndarray]:
    """One episode of a frozen table (lowest-index best action), recorded."""
    env = cup.Cup(1, CFG, seed=seed)
    rec: dict[str, list[float]] = {"t": [], "x": [], "th": [], "a": []}
    caught = False
    for k in range(CFG.max_steps):
        s = env.state()
        a = int(np.argmax(q[s[0]]))
        rec["t"].append(k * CFG.dt * CFG.substeps)
        rec["x"].append(float(env.x[0]))
        rec["th"].append(float(env.th[0]))
        rec["a"].append(float(cup.ACTIONS[a] * CFG.a_unit))
        _, term, c, _ = env.step(np.array([a]))
        if term[0]:
            caught = bool(c[0])
            break
    out = {k: np.array(v) for k, v in rec.items()}
    out["caught"] = np.array([caught])
    return out


def _pictures(c8: cup.CupCurve, cf: cup.CupCurve, swing: dict[str, np.ndarray], results: Path) -> None:
    block = 50
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    for curve, label, col in ((c8, "int8 core", "tab:blue"), (cf, "float64", "tab:orange")):
        k = curve.caught.shape[1] // block
        rate = curve.caught[:, : k * block].reshape(curve.caught.shape[0], k, block).mean(axis=2)
        xs = (np.arange(k) + 1) * block
        axes[0].plot(xs, np.median(rate, axis=0), color=col, label=f"{label}, median over {SEEDS} seeds")
        axes[0].fill_between(
            xs, np.percentile(rate, 10, axis=0), np.percentile(rate, 90, axis=0), color=col, alpha=0.2
        )
        ret = curve.returns[:, : k * block].reshape(curve.returns.shape[0], k, block).mean(axis=2)
        axes[1].plot(xs, np.median(ret, axis=0), color=col, label=label)
        axes[1].fill_between(
            xs, np.percentile(ret, 10, axis=0), np.percentile(ret, 90, axis=0), color=col, alpha=0.2
        )
    axes[0].set_title(f"Ball in a cup, Q(lambda): share of episodes caught (blocks of {block})")
    axes[0].set_xlabel("episodes")
    axes[0].set_ylim(0, 1)
    axes[0].legend(fontsize=8)
    axes[1].set_title("return per episode (10th-90th percentile band)")
    axes[1].set_xlabel("episodes")
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(results / "traces-cup-curve.png", dpi=110)
    plt.close(fig)

    fig = plt.figure(figsize=(12, 5.2))
    ax1 = fig.add_subplot(2, 2, 1)
    ax1.plot(swing["t"], np.degrees(cup.wrap(swing["th"])), color="tab:blue")
    ax1.axhline(180, color="k", lw=0.5)
    ax1.axhline(-180, color="k", lw=0.5)
    ax1.set_ylabel("rope angle, deg (0 down)")
    caught = " (caught)" if swing["caught"][0] else " (not caught)"
    ax1.set_title(f"one swing of seed {int(swing['seed'][0])}'s int8 table, frozen{caught}")
    ax2 = fig.add_subplot(2, 2, 3, sharex=ax1)
    ax2.plot(swing["t"], swing["x"], color="tab:green", label="hand x, m")
    ax2.step(swing["t"], swing["a"] / 10, color="tab:red", lw=0.7, label="acceleration / 10, m/s^2")
    ax2.axhline(CFG.rail[0], color="k", lw=0.5)
    ax2.axhline(CFG.rail[1], color="k", lw=0.5)
    ax2.set_xlabel("s")
    ax2.legend(fontsize=7)
    ax3 = fig.add_subplot(1, 2, 2)
    n = len(swing["t"])
    for j, k in enumerate(np.linspace(0, n - 1, 12).astype(int)):
        x0, th = swing["x"][k], swing["th"][k]
        bx, by = x0 + CFG.rope * np.sin(th), -CFG.rope * np.cos(th)
        shade = 0.25 + 0.75 * j / 11
        ax3.plot([x0, bx], [0, by], color=(0, 0, 0, shade), lw=1)
        ax3.plot(bx, by, "o", color=(0.1, 0.3, 0.9, shade))
        ax3.plot(x0, 0, "s", color=(0.9, 0.3, 0.1, shade), ms=4)
    ax3.plot(CFG.rail, [0, 0], color="0.5", lw=3, alpha=0.4)
    ax3.set_aspect("equal")
    ax3.set_title("hand, rope and ball at 12 moments (later: darker)")
    fig.tight_layout()
    fig.savefig(results / "traces-cup-swing.png", dpi=110)
    plt.close(fig)


def _stable(curve: cup.CupCurve) -> str:
    at = curve.stable_at(10)
    got = sorted(a for a in at if a is not None)
    if not got:
        return f"0 of {len(at)} seeds"
    return f"{len(got)} of {len(at)} seeds; median {int(np.median(got))} (first {got[0]}, last {got[-1]})"


def cup_traces(results: Path, episodes: int = EPISODES) -> tuple[list, list[str]]:
    seeds = list(range(1, SEEDS + 1))
    i8 = Int8Runs(seeds)
    c8 = cup.run_episodes(i8.step, i8.episode_start, SEEDS, episodes, CFG, seed=7)
    fl = cup.FloatQLambda(SEEDS, 0.4, 0.99, 0.9, EPS, seed=1)
    cf = cup.run_episodes(fl.step, fl.episode_start, SEEDS, episodes, CFG, seed=7)
    # the picture: the first seed whose frozen table catches the ball (or seed 1's attempt)
    demo, swing = 1, greedy_swing(i8.cores[0].table().astype(np.int64))
    for k, core in enumerate(i8.cores):
        tried = greedy_swing(core.table().astype(np.int64))
        if tried["caught"][0]:
            demo, swing = k + 1, tried
            break
    swing["seed"] = np.array([demo])
    _pictures(c8, cf, swing, results)
    rows = []
    for label, curve in (("int8 core", c8), ("float64", cf)):
        last = curve.caught[:, -200:].mean(axis=1) * 100
        fall = (curve.returns[:, -200:] < -400).mean() * 100
        rows.append(
            [
                label,
                f"{np.median(curve.caught[:, :200].mean(axis=1)) * 100:.0f}%",
                f"{np.median(last):.0f}% ({np.percentile(last, 10):.0f}-{np.percentile(last, 90):.0f})",
                f"{fall:.0f}%",
                _stable(curve),
            ]
        )
    notes = [
        f"Ball in a cup: {SEEDS} seeds, {episodes} episodes each (at most {CFG.max_steps} control steps of "
        f"{CFG.dt * CFG.substeps:.2f} s), Watkins's Q(lambda), replacing traces, epsilon {EPS}; int8: alpha "
        f"102/256, gamma 127/128, lambda 115/128, the lecture's rewards x {REWARD_UNITS} as int16 at reward "
        f"shift {SHIFT} (1 LSB = 8 units), stochastic rounding, a trace list of {CAP}. "
        "Physics and constants: sim/rltasks/README.md.",
        f"The picture's swing, seed {demo}'s int8 table frozen (the first seed whose frozen table catches "
        f"from the picture's start, else seed 1): {'caught' if swing['caught'][0] else 'NOT caught'} "
        f"after {swing['t'][-1]:.2f} s.",
    ]
    head = [
        "learner",
        "caught, episodes 1-200 (median)",
        "caught, last 200 (median, 10th-90th)",
        "left the rail, last 200",
        "stable swing-up (10 catches in a row) from episode",
    ]
    return [("Ball in a cup with Q(lambda): 16 seeds", head, rows)], notes
