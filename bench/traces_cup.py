"""Ball in a cup (sim/rltasks/cup.py) learned with Watkins's Q(lambda), the
lecture's alpha 0.4, gamma 0.99, lambda 0.9: the int8 trace core (C,
through ctypes, one learner per seed) beside float64, 16 seeds each."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from brickrl.core import fixedpoint as fp
from brickrl.core.mirror_trace import REPLACE, WATKINS, TraceParams
from brickrl.core.tracelib import CTraceCore
from brickrl_sim.rltasks import cup

SEEDS = list(range(16))  # reported; the constants were tuned on seeds 100-115
EPISODES = 1500
EPS0, EPS_OVER = 0.05, 900  # epsilon 0.05 down linearly to 0 at episode 900, then greedy
# Optimistic initial values: every action starts worth a catch (+1000), so a
# swing that has not caught wears its values down and the learner tries
# another, long after epsilon is 0 (from 0, 10 of 16 int8 seeds and 12 of
# 16 float64 seeds reached a stable swing-up in 1,000 episodes).
FLOAT_Q0 = 1000.0
REWARD_UNITS = 8  # the core gets the lecture's reward x 8 as int16 ...
SHIFT = -6  # ... times 2^-6: 1 LSB = 8 reward units, +1000 = 125 LSB, -500 = -62.5 LSB
INT8_Q0 = round(FLOAT_Q0 * REWARD_UNITS * 2.0**SHIFT)  # LSB: 125
CAP = 64
CFG = cup.CupConfig()


def eps_byte(episode: int) -> int:
    return round(256 * float(cup.epsilon_at(episode, EPS0, EPS_OVER)))  # 13/256 .. 0


def int8_params(seed: int, eps: int) -> TraceParams:
    # alpha 102/256 = 0.398, gamma 127/128 = 0.992, lambda 115/128 = 0.898; set_params restarts
    # the core's PRNG from the seed, so each epsilon step gets its own stream
    mixed = (seed * 7919 + eps * 104729 + 1) & 0xFFFFFFFF
    return TraceParams(WATKINS, fp.ROUND_STOCHASTIC, 102, 127, eps, 115, REPLACE, SHIFT, mixed)


class Int8Runs:
    """One C core per seed; epsilon follows the schedule, changed (qt_set_params,
    which also clears the traces) only between episodes."""

    def __init__(self, seeds: list[int]) -> None:
        self.seeds = seeds
        self.eps = [eps_byte(0)] * len(seeds)
        p = [int8_params(s, self.eps[0]) for s in seeds]
        self.cores = [CTraceCore(cup.N_STATES, cup.N_ACTIONS, CAP, q) for q in p]
        for c in self.cores:
            c.load_table(bytes([INT8_Q0]) * (cup.N_STATES * cup.N_ACTIONS))
        self.ep = [0] * len(seeds)

    def _ended(self, i: int) -> None:
        self.ep[i] += 1
        b = eps_byte(self.ep[i])
        if b != self.eps[i]:
            self.eps[i] = b
            self.cores[i].set_params(int8_params(self.seeds[i], b))

    def step(self, s, r, term):  # type: ignore[no-untyped-def]
        rr = np.clip(np.rint(r * REWARD_UNITS), -32768, 32767).astype(np.int64)
        out = []
        for i, c in enumerate(self.cores):
            o = c.step(int(s[i]), int(rr[i]), bool(term[i]))
            if term[i]:
                self._ended(i)
            out.append(-1 if o is None else o[0])
        return np.array(out, dtype=np.int64)

    def episode_start(self, which) -> None:  # type: ignore[no-untyped-def]
        for i in np.flatnonzero(which):
            self.cores[i].episode_start()
            self._ended(int(i))


class FloatRuns:
    """float64 Watkins's Q(lambda), epsilon per run on the same schedule."""

    def __init__(self, runs: int, seed: int) -> None:
        self.fl = cup.FloatQLambda(runs, 0.4, 0.99, 0.9, EPS0, seed=seed)
        self.fl.q[:] = FLOAT_Q0
        self.ep = np.zeros(runs, dtype=np.int64)
        self.fl.eps = cup.epsilon_at(self.ep, EPS0, EPS_OVER)

    def step(self, s, r, term):  # type: ignore[no-untyped-def]
        self.ep += term
        self.fl.eps = cup.epsilon_at(self.ep, EPS0, EPS_OVER)
        return self.fl.step(s, r, term)

    def episode_start(self, which) -> None:  # type: ignore[no-untyped-def]
        self.ep += which
        self.fl.episode_start(which)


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
        axes[0].plot(xs, np.median(rate, axis=0), color=col, label=f"{label}, median over {len(SEEDS)} seeds")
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
    q1, q3 = np.percentile(got, [25, 75])
    return (
        f"{len(got)} of {len(at)} seeds; median {int(np.median(got))} "
        f"(25th-75th {q1:.0f}-{q3:.0f}, first {got[0]}, last {got[-1]})"
    )


def _held(curve: cup.CupCurve) -> str:
    """Seeds whose every one of the last 200 episodes was a catch."""
    return f"{int(curve.caught[:, -200:].all(axis=1).sum())} of {curve.caught.shape[0]}"


def cup_traces(results: Path, episodes: int = EPISODES) -> tuple[list, list[str]]:
    n = len(SEEDS)
    i8 = Int8Runs(SEEDS)
    c8 = cup.run_episodes(i8.step, i8.episode_start, n, episodes, CFG, seed=7)
    fr = FloatRuns(n, seed=SEEDS[0])
    cf = cup.run_episodes(fr.step, fr.episode_start, n, episodes, CFG, seed=7)
    # the picture: the first seed whose frozen table catches the ball (or the first seed's attempt)
    demo, swing = SEEDS[0], greedy_swing(i8.cores[0].table().astype(np.int64))
    for k, core in enumerate(i8.cores):
        tried = greedy_swing(core.table().astype(np.int64))
        if tried["caught"][0]:
            demo, swing = SEEDS[k], tried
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
                _held(curve),
                _stable(curve),
            ]
        )
    tables = np.array([core.table() for core in i8.cores])
    notes = [
        f"Ball in a cup: seeds {SEEDS[0]}-{SEEDS[-1]} (constants tuned on seeds 100-115), {episodes} "
        f"episodes each (at most {CFG.max_steps} control steps of {CFG.dt * CFG.substeps:.2f} s), the ball "
        f"starting hanging at rest, caught in the box |theta - pi| < {CFG.target_width:.4f} rad, |theta'| < "
        f"{CFG.target_speed} rad/s; Watkins's Q(lambda), replacing traces, epsilon {EPS0} down linearly to 0 "
        f"at episode {EPS_OVER} (int8: {eps_byte(0)}/256 .. 0 in steps of 1/256), every value starting "
        f"at a catch's worth (optimistic: float64 {FLOAT_Q0:.0f}, int8 {INT8_Q0} LSB); int8: alpha "
        f"102/256, gamma 127/128, lambda 115/128, the lecture's rewards x {REWARD_UNITS} as int16 at reward "
        f"shift {SHIFT} (1 LSB = 8 units), stochastic rounding, a trace list of {CAP}. "
        "Physics and constants: sim/rltasks/README.md.",
        f"int8 saturation: the largest return is 1000 + pi^2 = {(1000 + np.pi**2) / 8:.1f} LSB; after the "
        f"run {int((tables == 127).sum())} of the {n} tables' {tables.size} cells are at +127, "
        f"{int((tables == -128).sum())} at -128 (largest {int(tables.max())}, smallest {int(tables.min())}).",
        f"The picture's swing, seed {demo}'s int8 table frozen (the first seed whose frozen table catches "
        f"from the start, else seed {SEEDS[0]}): {'caught' if swing['caught'][0] else 'NOT caught'} "
        f"after {swing['t'][-1]:.2f} s.",
    ]
    head = [
        "learner",
        "caught, episodes 1-200 (median)",
        "caught, last 200 (median, 10th-90th)",
        "left the rail, last 200",
        "seeds catching in all of the last 200",
        "stable swing-up (10 catches in a row) from episode",
    ]
    return [(f"Ball in a cup with Q(lambda): {n} seeds", head, rows)], notes
