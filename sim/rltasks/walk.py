"""The random walk (Sutton and Barto, Example 6.2; the 19-state walk of
Example 7.1 and Figures 12.3 and 12.6) and its float64 learners.

States 0..n-1, the start in the middle (n // 2), each step left or right
with probability 1/2; stepping off the left end pays r_left, off the right
end r_right and ends the episode; gamma 1. The walks come from xorshift32
(13, 17, 5) seeded per run, a step right when the draw's top bit is set:
the same walks the C core's batch runner (firmware/port/host/trace_shim.c,
qv_random_walk) sees from the same seed, so the int8 core and the float64
reference learn from identical episodes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
_MASK = 0xFFFFFFFF
_ZERO_SEED = 0x6D2B79F5


@dataclass(frozen=True)
class Walk:
    n: int
    r_left: float
    r_right: float
    v0: float  # every estimate starts here

    def true_values(self) -> FloatArray:
        # gamma 1: the chance of leaving right from state i is (i + 1) / (n + 1)
        p = np.arange(1, self.n + 1) / (self.n + 1)
        return p * self.r_right + (1 - p) * self.r_left


WALK5 = Walk(5, 0.0, 1.0, 0.5)  # true values 1/6 .. 5/6
WALK19 = Walk(19, -1.0, 1.0, 0.0)  # true values -0.9 .. 0.9


def episodes(walk: Walk, count: int, seed: int) -> list[tuple[list[int], bool]]:
    """`count` episodes from one seed: the states visited (start first) and
    whether it left on the right."""
    x = (seed & _MASK) or _ZERO_SEED
    out = []
    for _ in range(count):
        s = walk.n // 2
        states = [s]
        while True:
            x ^= (x << 13) & _MASK
            x ^= x >> 17
            x ^= (x << 5) & _MASK
            if x >> 31:
                if s + 1 == walk.n:
                    out.append((states, True))
                    break
                s += 1
            else:
                if s == 0:
                    out.append((states, False))
                    break
                s -= 1
            states.append(s)
    return out


def td_lambda(
    walk: Walk,
    eps: list[tuple[list[int], bool]],
    alphas: FloatArray,
    lambdas: FloatArray,
    monte_carlo: bool = False,
) -> FloatArray:
    """Online TD(lambda) with accumulating traces (lambda 0: TD(0)), or
    every-visit constant-alpha Monte Carlo, for every (alpha, lambda) pair
    at once; the estimates after each episode, shape (episodes, pairs, n)."""
    k = len(alphas)
    v = np.full((k, walk.n), walk.v0)
    a = np.asarray(alphas, dtype=np.float64)[:, None]
    lam = np.asarray(lambdas, dtype=np.float64)[:, None]
    rows = np.arange(k)
    out = np.empty((len(eps), k, walk.n))
    for i, (states, right) in enumerate(eps):
        final = walk.r_right if right else walk.r_left
        if monte_carlo:
            # every visit, backwards; G is the final reward (gamma 1, no other reward)
            for s in reversed(states):
                v[:, s] += a[:, 0] * (final - v[:, s])
        else:
            e = np.zeros((k, walk.n))
            for t, s in enumerate(states):
                last = t + 1 == len(states)
                target = final if last else v[:, states[t + 1]]
                delta = target - v[:, s]
                e[rows, s] += 1.0
                v += a * delta[:, None] * e
                e *= lam
        out[i] = v
    return out


def rms(values: FloatArray, truth: FloatArray) -> FloatArray:
    """RMS error over the states (the last axis)."""
    return np.sqrt(((values - truth) ** 2).mean(axis=-1))
