"""Experiment: why the int8 core's cliff-walking returns differ from float64's
where they do (bench/cliff_gym.py measures the gaps; this asks why).

- Floor rounding and alpha: with floor rounding Q-learning's returns hardly
  move with alpha; the integer errors `e = r + boot - Q(s,a)` its updates
  meet say why.
- SARSA at alpha 1/8 with stochastic rounding: its gap to float64, taken
  apart into saturation (an instrumented and a counterfactual, unbounded
  copy of the core's update, Probe), value noise and reward scale.

Runs the benchmark's batch (bench.cliff_gym.batch_runs) and writes
experiments/results/cliff_int8.md:

    .venv/bin/python -m experiments.cliff_int8          # a minute or two
"""

from __future__ import annotations

import platform
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt
from bench.cliff_gym import (
    ALGOS,
    ALPHAS,
    EPS_BYTE,
    BoolArray,
    FloatTabular,
    IntArray,
    Runs,
    StepFn,
    Transitions,
    batch_runs,
    cell,
    gym_transitions,
    run,
    same_runs,
    saturating,
    seed_parser,
    shape,
    table,
)

from brickrl.core import fixedpoint as fp
from brickrl.core.mirror_vec import VecQCore

RESULTS = Path(__file__).parent / "results" / "cliff_int8.md"


class Probe(VecQCore):
    """VecQCore with instruments, for the measurements below.

    With the default bounds it is the core (the update is VecQCore's formula
    and PRNG draws, line for line) and counts: updates that saturated, the
    integer error `e = r + boot - Q(s,a)` of every update (by alpha and by
    whether it was a step into the cliff), and choices made in a row whose
    maximum a cliff action holds after its first fall (a value below 0).
    With wider bounds (and a wider dtype) it is a counterfactual core whose
    Q range does not end at -128 and 127, and which takes any reward.
    """

    def __init__(
        self,
        *args: object,
        cliff: BoolArray,
        bounds: tuple[int, int] = (fp.Q_MIN, fp.Q_MAX),
        log_errors: bool = False,
        **kwargs: object,
    ) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        self.lo, self.hi = bounds
        if bounds != (fp.Q_MIN, fp.Q_MAX):
            self.q = self.q.astype(np.int32)
        self.cliff = cliff
        self.log_errors = log_errors
        self.saturated = np.zeros(self.n, dtype=np.int64)
        self.cliff_at_max = np.zeros(self.n, dtype=np.int64)
        self.errors: dict[tuple[int, bool], dict[int, int]] = {}

    def step(
        self, s: npt.ArrayLike, r: npt.ArrayLike, terminal: npt.ArrayLike | None = None
    ) -> tuple[IntArray, BoolArray]:
        if (self.lo, self.hi) == (fp.Q_MIN, fp.Q_MAX):
            return super().step(s, r, terminal)
        # The counterfactual takes rewards beyond int8: VecQCore.step without its check.
        s, r = np.asarray(s, dtype=np.int64), np.asarray(r, dtype=np.int64)
        term = np.zeros(self.n, dtype=bool) if terminal is None else np.asarray(terminal, dtype=bool)
        live, learn = ~term, self.have_prev.copy()
        if self.algo == fp.SARSA:
            a, explored = self.select(s, live)
            self.update(self.prev_s, self.prev_a, r, s, np.where(live, a, 0), term, learn)
        else:
            self.update(self.prev_s, self.prev_a, r, s, np.zeros_like(s), term, learn)
            a, explored = self.select(s, live)
        self.prev_s = np.where(live, s, self.prev_s)
        self.prev_a = np.where(live, a, self.prev_a)
        self.have_prev = live
        return np.where(live, a, -1), explored & live

    def select(self, s: IntArray, mask: BoolArray) -> tuple[IntArray, BoolArray]:
        row = self.q[self._idx, s]
        at_max = (row == row.max(axis=1, keepdims=True)) & (row < 0)
        self.cliff_at_max += mask & (at_max & self.cliff[s]).any(axis=1)
        return super().select(s, mask)

    def update(
        self,
        s: IntArray,
        a: IntArray,
        r: IntArray,
        s2: IntArray,
        a2: IntArray,
        terminal: BoolArray,
        mask: BoolArray,
    ) -> None:
        i = self._idx
        a_next = a2 if self.algo == fp.SARSA else self.greedy(s2)
        boot = np.where(terminal, 0, self.q[i, s2, a_next].astype(np.int64))
        cur = self.q[i, s, a].astype(np.int64)
        if self.log_errors:
            err = r + boot - cur
            into_cliff = self.cliff[s, a]
            for al in np.unique(self.alpha):
                for c in (False, True):
                    m = mask & (self.alpha == al) & (into_cliff == c)
                    vals, counts = np.unique(err[m], return_counts=True)
                    h = self.errors.setdefault((int(al), c), {})
                    for v, k in zip(vals.tolist(), counts.tolist(), strict=True):
                        h[v] = h.get(v, 0) + k
        delta = r * fp.GAMMA_ONE + self.gamma * boot - cur * fp.GAMMA_ONE
        scaled = self.alpha * delta
        if self.rounding == fp.ROUND_HALF_UP:
            scaled = scaled + (1 << (fp.FRAC_BITS - 1))
        elif self.rounding == fp.ROUND_STOCHASTIC:
            scaled = scaled + (self._draw(mask) >> np.uint32(32 - fp.FRAC_BITS)).astype(np.int64)
        raw = cur + (scaled >> fp.FRAC_BITS)
        self.saturated += mask & ((raw < fp.Q_MIN) | (raw > fp.Q_MAX))
        new = np.clip(raw, self.lo, self.hi).astype(self.q.dtype)
        self.q[i[mask], s[mask], a[mask]] = new[mask]


class ValueTrace:
    """Wraps a learner's step; keeps max_a Q of every state every `every` calls."""

    def __init__(
        self, step: StepFn, table: Callable[[], npt.NDArray[np.number]], every: int = 10, keep: int = 300
    ) -> None:
        self.inner, self.table, self.every, self.keep = step, table, every, keep
        self.calls = 0
        self.snaps: list[npt.NDArray[np.float64]] = []

    def __call__(self, s: IntArray, r: IntArray, t: BoolArray) -> IntArray:
        self.calls += 1
        if self.calls % self.every == 0:
            self.snaps.append(self.table().max(axis=2).astype(np.float64))
            if len(self.snaps) > 2 * self.keep:
                del self.snaps[: -self.keep]
        return self.inner(s, r, t)

    def noise(self, states: IntArray, scale: float) -> float:
        """Standard deviation over the last `keep` snapshots of each value, mean over runs and `states`."""
        v = np.array(self.snaps[-self.keep :])[:, :, states] / scale
        return float(v.std(axis=0).mean())


def floor_alpha(
    env: Transitions, res: dict[tuple[str, str, str], Runs], seeds: IntArray
) -> tuple[list[str], list[list[str]]]:
    """Does floor rounding ignore alpha, and why."""
    n, n_al = len(seeds), len(ALPHAS)
    lines = []
    for an, _ in ALGOS:
        ref = res[an, ALPHAS[0][0], "floor"]
        counts = [f"{same_runs(ref, res[an, al, 'floor'])}/{n} at {al}" for al, _ in ALPHAS[1:]]
        lines.append(f"{an}, floor: all 500 returns identical to alpha 1/2's in " + " and ".join(counts))
    cliff = env.reward <= -100
    alphas = np.repeat([b for _, b in ALPHAS], n)
    probe = Probe(
        n * n_al,
        env.n_states,
        env.n_actions,
        fp.QLEARN,
        fp.ROUND_FLOOR,
        alphas,
        fp.GAMMA_ONE,
        EPS_BYTE,
        np.tile(seeds, n_al),
        cliff=cliff,
        log_errors=True,
    )
    pr = run(env, lambda s, r, t: probe.step(s, r, t)[0], n * n_al)
    for k, (al, _) in enumerate(ALPHAS):
        if not np.array_equal(pr.returns[k * n : (k + 1) * n], res["qlearn", al, "floor"].returns):
            raise SystemExit("Probe differs from VecQCore")
    rows = []
    for al, ab in ALPHAS:
        for c in (False, True):
            h = probe.errors.get((ab, c), {})
            tot = sum(h.values())
            common = sorted(h.items(), key=lambda x: -x[1])[:3]
            rows.append(
                [
                    al,
                    "into the cliff (r = -100)" if c else "every other step (r = -1)",
                    f"{tot:,}",
                    f"{min(h)} .. {max(h)}",
                    ", ".join(f"{e}: {k / tot:.1%}" for e, k in common),
                ]
            )
    q = probe.q.reshape(n_al, n, env.n_states, env.n_actions)
    at_max = probe.cliff_at_max.reshape(n_al, n)
    parted = [
        int(seeds[i])
        for i in range(n)
        if not (res["qlearn", "1/2", "floor"].returns[i] == res["qlearn", "1/8", "floor"].returns[i]).all()
    ]
    hit = [int(seeds[i]) for i in np.nonzero(at_max[2])[0]]

    def some(xs: list[int]) -> str:
        return ", ".join(map(str, xs[:10])) + (", ..." if len(xs) > 10 else "") if xs else "none"

    lines += [
        f"qlearn, floor, final tables at 1/2 and 0.45: {int((q[0] != q[1]).sum())} cell(s) differ "
        f"over {n} runs, {int(((q[0] != q[1]) & cliff).sum())} of them cliff actions (the cell of a "
        "step into the cliff)",
        "qlearn, floor: choices made in a row whose maximum a cliff action held after its first fall "
        f"(value below 0): {int(at_max[0].sum())} at 1/2, {int(at_max[1].sum())} at 0.45, "
        f"{int(at_max[2].sum())} at 1/8, in {len(hit)} runs (seeds {some(hit)}); the {len(parted)} runs "
        f"at 1/8 whose returns part from 1/2's (seeds {some(parted)}) are "
        f"{'all' if set(parted) <= set(hit) else 'NOT all'} among them",
    ]
    return lines, rows


Case = tuple[str, int, str, int, tuple[int, int] | None]
WIDE = (-(2**30), 2**30)
SARSA_CASES: list[Case] = [
    # learner, alpha byte, what the learner sees, reward scale k, Q bounds (None: float64)
    ("float64", 128, "r", 1, None),
    ("int8 stochastic (the core)", 128, "r", 1, (fp.Q_MIN, fp.Q_MAX)),
    ("float64", 32, "r", 1, None),
    ("int8 stochastic (the core)", 32, "r", 1, (fp.Q_MIN, fp.Q_MAX)),
    ("int8 stochastic, Q range unbounded", 32, "r", 1, WIDE),
    ("float64", 32, "2r, saturated (cliff -128)", 2, None),
    ("int8 stochastic (the core)", 32, "2r, saturated (cliff -128)", 2, (fp.Q_MIN, fp.Q_MAX)),
    ("int8 stochastic, Q range unbounded", 32, "2r (cliff -200)", 2, WIDE),
    ("int8 stochastic (the core)", 32, "3r, saturated (cliff -128)", 3, (fp.Q_MIN, fp.Q_MAX)),
    ("int8 stochastic (the core)", 32, "4r, saturated (cliff -128)", 4, (fp.Q_MIN, fp.Q_MAX)),
]


def sarsa_gap(
    env: Transitions, res: dict[tuple[str, str, str], Runs], seeds: IntArray
) -> tuple[list[list[str]], list[str]]:
    """SARSA at 1/8 with stochastic rounding: what the gap to float64 is made of."""
    n, cliff, rows, notes = len(seeds), env.reward <= -100, [], []
    path_states = np.arange(36)  # rows 0-2, where the agent walks
    label = {128: "1/2", 32: "1/8"}
    for name, ab, seen, k, bounds in SARSA_CASES:
        wide = bounds == WIDE
        m = None if k == 1 else ((lambda r, k=k: r * k) if wide else saturating(k))
        if bounds is None:
            f = FloatTabular(seeds, env.n_states, env.n_actions, fp.SARSA, ab / 256, EPS_BYTE / 256)
            trace = ValueTrace(f.step, lambda f=f: f.q)
            sat = "-"
        else:
            p = Probe(
                n,
                env.n_states,
                env.n_actions,
                fp.SARSA,
                fp.ROUND_STOCHASTIC,
                ab,
                fp.GAMMA_ONE,
                EPS_BYTE,
                seeds,
                cliff=cliff,
                bounds=bounds,
            )
            trace = ValueTrace(lambda s, r, t, p=p: p.step(s, r, t)[0], lambda p=p: p.q)
        r = run(env, trace, n, learner_reward=m)
        if bounds is not None:
            sat = f"{p.saturated.mean():.1f}" + (" (would be)" if wide else "")
            core = res["sarsa", label[ab], "stochastic"]
            if k == 1 and not wide and not np.array_equal(r.returns, core.returns):
                raise SystemExit("Probe differs from VecQCore")
            if k == 1 and wide:
                notes.append(
                    f"SARSA 1/8, stochastic, unbounded Q range: {same_runs(r, core)}/{n} runs have the "
                    "core's 500 returns exactly"
                )
        c, ref = cell(r), cell(res["sarsa", label[ab], "float64"])
        rows.append(
            [name, label[ab], seen, c.text(), c.gap(ref), shape(r), sat, f"{trace.noise(path_states, k):.2f}"]
        )
    return rows, notes


def main(argv: Sequence[str] | None = None) -> None:
    args = seed_parser(__doc__, RESULTS).parse_args(argv)
    t0 = time.time()
    env = gym_transitions()
    seeds = np.arange(args.first, args.first + args.runs, dtype=np.int64)
    res = batch_runs(env, seeds)
    floor_lines, err_rows = floor_alpha(env, res, seeds)
    gap_rows, gap_notes = sarsa_gap(env, res, seeds)
    md = [
        "# Experiment: the int8 core's cliff-walking gaps, taken apart\n",
        f"Made by `.venv/bin/python -m experiments.cliff_int8` on {time.strftime('%Y-%m-%d')}, "
        f"{platform.machine()}, Python {platform.python_version()}, in {time.time() - t0:.0f} s; "
        f"the runs of bench/results/cliff_gym.md (seeds {seeds[0]}..{seeds[-1]}).\n",
        "## Floor rounding and alpha\n",
        "\n".join(f"- {x}" for x in floor_lines) + "\n",
        "Integer errors `e = r + boot - Q(s,a)` of Q-learning's updates with floor rounding, all runs:\n",
        table(["alpha", "update", "updates", "e range", "most common e"], err_rows),
        f"## SARSA at 1/8, stochastic rounding: the gap (seeds {seeds[0]}..{seeds[-1]})\n",
        "Returns in the environment's units whatever the learner sees; gaps to float64 with r at the "
        "same alpha. Saturated updates: updates whose result fell outside -128..127 (the unbounded "
        "counterfactual: would have). Value noise: standard deviation of max_a Q(s) over the last "
        "3,000 steps (a snapshot every 10), mean over runs and the 36 states of rows 0-2, in reward "
        "units (the core's units / k).\n",
        table(
            [
                "learner",
                "alpha",
                "learner sees",
                "return",
                "gap",
                "episodes 401-500",
                "saturated updates/run",
                "value noise",
            ],
            gap_rows,
        ),
        "## Notes\n",
        "\n".join(f"- {x}" for x in gap_notes) + "\n",
    ]
    text = "\n".join(md)
    print(text)
    if not args.no_write:
        RESULTS.parent.mkdir(exist_ok=True)
        RESULTS.write_text(text)
        print(f"written to {RESULTS}")


if __name__ == "__main__":
    main()
