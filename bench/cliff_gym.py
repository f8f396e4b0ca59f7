"""Cliff walking on Gymnasium's own CliffWalking-v1: the int8 core beside float64.

One run per seed (default 1000..1049), 500 episodes each, mean online return
of episodes 401-500, epsilon 26/256, gamma 1, for Q-learning and SARSA at
alpha 128/256, 115/256 and 32/256, with floor, stochastic and half-up
rounding. The float64 learner uses the same rates as the bytes (alpha =
byte / 256, epsilon = 26 / 256).

The transitions are gymnasium's: the vectorised runs step through the table
`CliffWalking-v1` builds for itself (env.unwrapped.P, deterministic, checked
to be), and a subset of runs is replayed through `env.step` itself, with the
C core (libqcore.so) as the int8 learner, and must give the same per-episode
returns as the vectorised mirror. Nothing is random in the environment: the
reset seed (the run's seed) is passed to env.reset but changes nothing.

Then: the int8 core handed twice the reward (saturated to int8). Why floor
rounding makes Q-learning ignore alpha, and what SARSA's gap at alpha 1/8
is made of, are experiments on these runs (experiments/cliff_int8.py).

    .venv/bin/python -m bench.cliff_gym       # about a minute; writes bench/results/cliff_gym.md
    .venv/bin/python -m bench.cliff_gym --first 2000 --runs 500 --replay 0 --no-write   # tighter
"""

from __future__ import annotations

import argparse
import platform
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
import numpy.typing as npt

from brickrl.core import fixedpoint as fp
from brickrl.core.corelib import CCore
from brickrl.core.mirror_vec import VecQCore

ENV_ID = "CliffWalking-v1"
EPISODES, FIRST, LAST = 500, 401, 500
EPS_BYTE = 26
ALPHAS: list[tuple[str, int]] = [("1/2", 128), ("0.45", 115), ("1/8", 32)]
ALGOS: list[tuple[str, int]] = [("qlearn", fp.QLEARN), ("sarsa", fp.SARSA)]
ROUNDINGS: list[tuple[str, int]] = [
    ("stochastic", fp.ROUND_STOCHASTIC),
    ("floor", fp.ROUND_FLOOR),
    ("half-up", fp.ROUND_HALF_UP),
]
# Half-up rounds alpha * (-1) to 0: the step cost never registers, Q-learning walks at random
# (about 1,100 steps an episode). A batch stops here; the others finish long before.
STEP_CAP = 80_000
RESULTS = Path(__file__).parent / "results" / "cliff_gym.md"

IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]
# A learner: step(states, rewards, terminal) -> actions (-1 where terminal).
StepFn = Callable[[IntArray, IntArray, BoolArray], IntArray]
RewardMap = Callable[[IntArray], IntArray]


# --- the environment -------------------------------------------------------


@dataclass(frozen=True)
class Transitions:
    """A deterministic tabular environment: next state, reward, terminal."""

    next_state: IntArray  # (n_states, n_actions)
    reward: IntArray
    terminal: BoolArray
    start: int

    @property
    def n_states(self) -> int:
        return int(self.next_state.shape[0])

    @property
    def n_actions(self) -> int:
        return int(self.next_state.shape[1])


def gym_transitions(env_id: str = ENV_ID) -> Transitions:
    """The table gymnasium's env steps through, checked to be deterministic."""
    env = gym.make(env_id)
    u = env.unwrapped
    n_s, n_a = int(u.observation_space.n), int(u.action_space.n)  # type: ignore[attr-defined]
    nxt = np.zeros((n_s, n_a), dtype=np.int64)
    rew = np.zeros((n_s, n_a), dtype=np.int64)
    term = np.zeros((n_s, n_a), dtype=bool)
    for s in range(n_s):
        for a in range(n_a):
            outcomes = u.P[s][a]  # type: ignore[attr-defined]
            if len(outcomes) != 1 or outcomes[0][0] != 1.0:
                raise SystemExit(f"{env_id} is not deterministic at state {s} action {a}: {outcomes}")
            _, s2, r, t = outcomes[0]
            nxt[s, a], rew[s, a], term[s, a] = int(s2), int(r), bool(t)
    start, _ = env.reset(seed=0)
    env.close()
    return Transitions(nxt, rew, term, int(start))


@dataclass
class Runs:
    returns: npt.NDArray[np.float64]  # (runs, episodes), nan: never finished
    lengths: npt.NDArray[np.float64]  # steps per episode
    falls: npt.NDArray[np.float64]  # steps into the cliff per episode
    steps: int  # loop iterations (the slowest run's steps)

    def window(self, a: npt.NDArray[np.float64] | None = None) -> npt.NDArray[np.float64]:
        return (self.returns if a is None else a)[:, FIRST - 1 : LAST]

    def finished(self) -> bool:
        return not np.isnan(self.window()).any()

    def select(self, rows: slice | IntArray) -> Runs:
        return Runs(self.returns[rows], self.lengths[rows], self.falls[rows], self.steps)


def run(
    env: Transitions,
    step: StepFn,
    runs: int,
    episodes: int = EPISODES,
    max_steps: int = STEP_CAP,
    learner_reward: RewardMap | None = None,
) -> Runs:
    """Drive `runs` independent learners until each has finished `episodes`.

    The learner sees learner_reward(r) (the environment's reward when None);
    returns are counted in the environment's rewards. After the goal the
    learner gets one terminal step, then the start state with reward 0, the
    same call pattern as brickrl.tasks.cliff.run_episodes. Stops after max_steps.
    """
    s = np.full(runs, env.start, dtype=np.int64)
    rew = np.zeros(runs, dtype=np.int64)
    term = np.zeros(runs, dtype=bool)
    ep = np.zeros(runs, dtype=np.int64)
    ret = np.zeros(runs, dtype=np.int64)
    length = np.zeros(runs, dtype=np.int64)
    fall = np.zeros(runs, dtype=np.int64)
    out = [np.full((runs, episodes), np.nan) for _ in range(3)]
    idx = np.arange(runs)
    n = 0
    while ep.min() < episodes and n < max_steps:
        seen = rew if learner_reward is None else learner_reward(rew)
        a = step(s, seen, term)
        n += 1
        live = ~term
        aa = np.where(live, a, 0)
        s2, r, t = env.next_state[s, aa], env.reward[s, aa], env.terminal[s, aa]
        s = np.where(live, s2, env.start)
        rew = np.where(live, r, 0)
        ret += rew
        length += live
        fall += live & (r <= -100)
        term = live & t
        done = term & (ep < episodes)
        for o, v in zip(out, (ret, length, fall), strict=True):
            o[idx[done], ep[done]] = v[done]
        ep += term
        ret[term], length[term], fall[term] = 0, 0, 0
    return Runs(out[0], out[1], out[2], n)


# --- learners --------------------------------------------------------------


class FloatTabular:
    """float64 tabular Q-learning / SARSA, epsilon-greedy, random tie-break.

    Learner i draws from its own numpy Generator(seeds[i]), three uniforms
    per call whatever it needs, so a run's numbers depend on its seed only
    (and the batch can be replayed one run at a time through gymnasium).
    Same call semantics as the core's qc_step: terminal learns with boot 0
    and chooses nothing; SARSA chooses a' before it learns.
    """

    CHUNK = 1024

    def __init__(
        self,
        seeds: Sequence[int] | IntArray,
        n_states: int,
        n_actions: int,
        algo: int,
        alpha: float | npt.ArrayLike,
        epsilon: float,
        gamma: float = 1.0,
    ) -> None:
        b = len(seeds)
        self.rngs = [np.random.default_rng(int(x)) for x in seeds]
        self.q = np.zeros((b, n_states, n_actions))
        self.algo, self.eps, self.gamma = algo, epsilon, gamma
        self.alpha = np.broadcast_to(np.asarray(alpha, dtype=np.float64), (b,)).copy()
        self.n_actions = n_actions
        self.prev_s = np.zeros(b, dtype=np.int64)
        self.prev_a = np.zeros(b, dtype=np.int64)
        self.have = np.zeros(b, dtype=bool)
        self.idx = np.arange(b)
        self._buf = np.zeros((b, 0, 3))
        self._pos = 0

    def _uniforms(self) -> npt.NDArray[np.float64]:
        if self._pos == self._buf.shape[1]:
            self._buf = np.stack([g.random((self.CHUNK, 3)) for g in self.rngs])
            self._pos = 0
        u = self._buf[:, self._pos]
        self._pos += 1
        return u

    def step(self, s: IntArray, r: IntArray, term: BoolArray) -> IntArray:
        u = self._uniforms()
        i = self.idx
        row = self.q[i, s]
        top = row == row.max(axis=1, keepdims=True)
        ties = top.sum(axis=1)
        k = (u[:, 2] * ties).astype(np.int64)
        greedy = np.argmax(top & (np.cumsum(top, axis=1) - 1 == k[:, None]), axis=1)
        rand = (u[:, 1] * self.n_actions).astype(np.int64)
        a = np.where(u[:, 0] < self.eps, rand, greedy)
        boot = row[i, a] if self.algo == fp.SARSA else row.max(axis=1)
        boot = np.where(term, 0.0, boot)
        ps, pa = self.prev_s, self.prev_a
        upd = self.alpha * (r + self.gamma * boot - self.q[i, ps, pa])
        self.q[i, ps, pa] += np.where(self.have, upd, 0.0)
        live = ~term
        self.prev_s, self.prev_a, self.have = np.where(live, s, ps), np.where(live, a, pa), live
        return np.where(live, a, -1)


# --- the runs ----------------------------------------------------------------


def int8_runs(
    env: Transitions, algo: int, rounding: int, alphas: IntArray, seeds: IntArray
) -> tuple[Runs, VecQCore]:
    v = VecQCore(
        len(seeds), env.n_states, env.n_actions, algo, rounding, alphas, fp.GAMMA_ONE, EPS_BYTE, seeds
    )
    return run(env, lambda s, r, t: v.step(s, r, t)[0], len(seeds)), v


def float_runs(env: Transitions, algo: int, alphas: IntArray, seeds: IntArray) -> tuple[Runs, FloatTabular]:
    f = FloatTabular(seeds, env.n_states, env.n_actions, algo, alphas / 256, EPS_BYTE / 256)
    return run(env, f.step, len(seeds)), f


def gym_episodes(
    seed: int, learner: Callable[[int, int, bool], int | None], episodes: int = EPISODES
) -> list[int]:
    """One learner on gymnasium's env itself, env.step by env.step."""
    env = gym.make(ENV_ID)
    obs, _ = env.reset(seed=seed)
    r, term, ret, out = 0, False, 0, []
    while len(out) < episodes:
        a = learner(int(obs), int(r), term)
        if term:
            out.append(ret)
            obs, _ = env.reset()
            r, term, ret = 0, False, 0
            continue
        assert a is not None
        obs, rr, term, trunc, _ = env.step(a)
        r = int(rr)
        ret += r
        assert not trunc
    env.close()
    return out


def c_core_learner(algo: int, rounding: int, alpha: int, seed: int) -> Callable[[int, int, bool], int | None]:
    core = CCore(48, 4, fp.Params(algo, rounding, alpha, fp.GAMMA_ONE, EPS_BYTE, seed))

    def step(s: int, r: int, t: bool) -> int | None:
        out = core.step(s, r, t)
        return None if out is None else out[0]

    return step


def float_learner(algo: int, alpha: int, seed: int) -> Callable[[int, int, bool], int | None]:
    f = FloatTabular([seed], 48, 4, algo, alpha / 256, EPS_BYTE / 256)

    def step(s: int, r: int, t: bool) -> int | None:
        a = int(f.step(np.array([s]), np.array([r]), np.array([t]))[0])
        return None if t else a

    return step


# --- statistics --------------------------------------------------------------


@dataclass(frozen=True)
class Cell:
    mean: float
    se: float
    done: float  # share of episodes 401-500 finished

    def text(self) -> str:
        if self.done < 1.0:
            return f"stalled ({self.done:.0%} of episodes 401-500 done in {STEP_CAP:,} steps)"
        return f"{self.mean:.1f} ± {self.se:.1f}"

    def gap(self, ref: Cell) -> str:
        if self.done < 1.0:
            return "-"
        return f"{self.mean - ref.mean:+.1f} ± {np.hypot(self.se, ref.se):.1f}"


def cell(r: Runs) -> Cell:
    w = r.window()
    if not r.finished():
        return Cell(float("nan"), float("nan"), float((~np.isnan(w)).mean()))
    per_run = w.mean(axis=1)
    return Cell(float(per_run.mean()), float(per_run.std(ddof=1) / np.sqrt(len(per_run))), 1.0)


def shape(r: Runs) -> str:
    """Mean steps and falls per episode (return = -steps - 99 falls), median return."""
    if not r.finished():
        return "-"
    w, n, f = r.window(), r.window(r.lengths), r.window(r.falls)
    return f"{n.mean():.1f} steps, {f.mean():.3f} falls; median {np.median(w):.0f}"


def table(head: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows]) + "\n"


def same_runs(a: Runs, b: Runs) -> int:
    """Runs whose 500 per-episode returns are identical in a and b."""
    return int((a.returns == b.returns).all(axis=1).sum())


# --- the report --------------------------------------------------------------


def check_env(env: Transitions) -> list[str]:
    """gymnasium's table against brickrl.tasks.cliff.move, and the version used."""
    from brickrl.tasks import cliff

    s = np.repeat(np.arange(env.n_states), env.n_actions)
    a = np.tile(np.arange(env.n_actions), env.n_states)
    s2, r = cliff.move(s, a)
    same = (
        np.array_equal(s2, env.next_state.ravel())
        and np.array_equal(r, env.reward.ravel())
        and np.array_equal(s2 == cliff.GOAL, env.terminal.ravel())
        and env.start == cliff.START
    )
    if not same:
        raise SystemExit(f"{ENV_ID}'s transitions differ from brickrl.tasks.cliff.move")
    return [
        f"gymnasium {gym.__version__}, `{ENV_ID}` (ids with Cliff in the registry: "
        f"{', '.join(k for k in gym.registry if 'Cliff' in k)}), not slippery, no TimeLimit "
        f"(max_episode_steps {gym.spec(ENV_ID).max_episode_steps}).",
        f"Its transition table (env.unwrapped.P, all {env.n_states} x {env.n_actions} pairs, "
        "deterministic) equals brickrl.tasks.cliff.move's: -1 a step; a step into the cliff gives -100 and "
        "puts the agent back on the start without ending the episode; only entering the goal ends it. "
        "(Its version history: v1 added the optional slippery variant.)",
    ]


def replay(res: dict[tuple[str, str, str], Runs], seeds: IntArray, count: int) -> str:
    """Runs again through env.step itself: the C core and the float64 learner."""
    done, bad = 0, []
    for an, algo in ALGOS:
        for al, ab in ALPHAS:
            for i, seed in enumerate(seeds[:count].tolist()):
                todo = [(rn, c_core_learner(algo, rnd, ab, seed)) for rn, rnd in ROUNDINGS[:2]]
                if i == 0:
                    todo.append(("float64", float_learner(algo, ab, seed)))
                for rn, learner in todo:
                    done += 1
                    if not np.array_equal(res[an, al, rn].returns[i], gym_episodes(seed, learner)):
                        bad.append(f"{rn} {an} {al} seed {seed}")
    if bad:
        raise SystemExit("env.step replay differs from the vectorised runs: " + "; ".join(bad))
    if not done:
        return "No run replayed through env.step (--replay 0)."
    return (
        f"{done} runs replayed through `gym.make('{ENV_ID}')` and env.step, reset seed = the run's "
        f"seed: the C core itself (libqcore.so; stochastic and floor, every algorithm and alpha, seeds "
        f"{seeds[0]}..{seeds[count - 1]}) and the float64 learner (seed {seeds[0]}) give per-episode "
        "returns identical to the vectorised runs: the int8 numbers are the firmware's."
    )


def saturating(k: int) -> RewardMap:
    """The task hands the core k*r, saturated to int8 (the core takes no more)."""
    return lambda r: np.clip(r * k, fp.Q_MIN, fp.Q_MAX)


def seed_parser(doc: str | None, results: Path) -> argparse.ArgumentParser:
    """The seeds' options of this benchmark and of the experiments on its runs."""
    ap = argparse.ArgumentParser(description=(doc or "").splitlines()[0])
    ap.add_argument("--first", type=int, default=1000, help="first seed (default 1000)")
    ap.add_argument("--runs", type=int, default=50, help="seeds first..first+runs-1 (default 50)")
    ap.add_argument("--no-write", action="store_true", help=f"print only, do not write {results.name}")
    return ap


def batch_runs(env: Transitions, seeds: IntArray) -> dict[tuple[str, str, str], Runs]:
    """Every learner, the three alphas of a rule and rounding in one batch:
    runs by (algorithm, alpha, learner)."""
    n, n_al = len(seeds), len(ALPHAS)
    batch_seeds = np.tile(seeds, n_al)
    batch_alpha = np.repeat(np.array([b for _, b in ALPHAS], dtype=np.int64), n)
    res: dict[tuple[str, str, str], Runs] = {}
    for an, algo in ALGOS:
        batches = [("float64", float_runs(env, algo, batch_alpha, batch_seeds)[0])]
        batches += [(rn, int8_runs(env, algo, rnd, batch_alpha, batch_seeds)[0]) for rn, rnd in ROUNDINGS]
        v = VecQCore(
            n * n_al,
            env.n_states,
            env.n_actions,
            algo,
            fp.ROUND_STOCHASTIC,
            batch_alpha,
            fp.GAMMA_ONE,
            EPS_BYTE,
            batch_seeds,
        )
        scaled = run(env, lambda s, r, t, v=v: v.step(s, r, t)[0], n * n_al, learner_reward=saturating(2))
        batches.append(("stochastic 2r", scaled))
        for rn, runs in batches:
            for k, (al, _) in enumerate(ALPHAS):
                res[an, al, rn] = runs.select(slice(k * n, (k + 1) * n))
    return res


def main(argv: Sequence[str] | None = None) -> None:
    ap = seed_parser(__doc__, RESULTS)
    ap.add_argument("--replay", type=int, default=2, help="seeds replayed through env.step (default 2)")
    args = ap.parse_args(argv)
    t0 = time.time()
    env = gym_transitions()
    notes = check_env(env)
    seeds = np.arange(args.first, args.first + args.runs, dtype=np.int64)
    n = len(seeds)
    res = batch_runs(env, seeds)
    head = [
        "algorithm",
        "alpha",
        "float64",
        "int8 stochastic",
        "gap",
        "int8 floor",
        "gap",
        "int8 half-up",
        "gap",
    ]
    rows, shapes, scaled_rows = [], [], []
    for an, _ in ALGOS:
        for al, ab in ALPHAS:
            ref = cell(res[an, al, "float64"])
            row = [an, f"{al} ({ab}/256)", ref.text()]
            for rn, _ in ROUNDINGS:
                c = cell(res[an, al, rn])
                row += [c.text(), c.gap(ref)]
            rows.append(row)
            shapes.append([an, al] + [shape(res[an, al, x]) for x in ("float64", "stochastic", "floor")])
            c2 = cell(res[an, al, "stochastic 2r"])
            scaled_rows.append(
                [an, al, ref.text(), c2.text(), c2.gap(ref), shape(res[an, al, "stochastic 2r"])]
            )

    # 2. Proof: some runs through env.step itself, the C core as the int8 learner.
    notes.append(replay(res, seeds, args.replay))

    cmd = ".venv/bin/python -m bench.cliff_gym"
    if (args.first, args.runs) != (1000, 50):
        cmd += f" --first {args.first} --runs {args.runs}"
    md = [
        f"# Cliff walking on gymnasium's {ENV_ID}: the int8 core beside float64\n",
        f"Made by `{cmd}` on {time.strftime('%Y-%m-%d')}, {platform.machine()}, Python "
        f"{platform.python_version()}, in {time.time() - t0:.0f} s.\n",
        f"Mean online return of episodes {FIRST}-{LAST}, {n} runs, seeds {seeds[0]}..{seeds[-1]} "
        "(± standard error over runs; a gap's ± combines both sides'), epsilon 26/256, gamma 1; "
        "float64 at the bytes' rates (alpha = byte / 256, epsilon = 26 / 256):\n",
        table(head, rows),
        "What the returns are made of, episodes 401-500 (mean steps and falls per episode; "
        "return = -steps - 99 falls):\n",
        table(["algorithm", "alpha", "float64", "int8 stochastic", "int8 floor"], shapes),
        "The int8 core (stochastic) handed twice the reward, saturated to int8 "
        "(step -2, cliff -128 for -200); returns in the environment's units:\n",
        table(["algorithm", "alpha", "float64 (r)", "int8 stochastic (2r)", "gap", "episodes"], scaled_rows),
        "Why floor rounding makes Q-learning ignore alpha, and what SARSA's gap at 1/8 is made of: "
        "experiments/cliff_int8.py (experiments/results/cliff_int8.md).\n",
        "## Notes\n",
        "\n".join(f"- {x}" for x in notes) + "\n",
    ]
    text = "\n".join(md)
    print(text)
    if not args.no_write:
        RESULTS.write_text(text)
        print(f"written to {RESULTS}")


if __name__ == "__main__":
    main()
