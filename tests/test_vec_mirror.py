"""The vectorised mirror: learner i matches a scalar mirror (and so the C
core) fed learner i's transitions, parameters differing per learner."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from brickrl.core import fixedpoint as fp
from brickrl.core.corelib import CCore
from brickrl.core.mirror import QCore
from brickrl.core.mirror_vec import VecQCore


@settings(max_examples=40, deadline=None)
@given(algo=st.integers(0, 2), rounding=st.integers(0, 2), seed=st.integers(0, 2**31), n=st.integers(1, 16))
def test_each_learner_matches_the_scalar_mirror(algo: int, rounding: int, seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    ns, na, steps = 7, 5, 300
    alpha = rng.integers(0, 256, n)
    gamma = rng.integers(0, 129, n)
    eps = rng.integers(0, 256, n)
    seeds = rng.integers(0, 2**32, n)
    vec = VecQCore(n, ns, na, algo, rounding, alpha, gamma, eps, seeds)
    scalars = [
        QCore(ns, na, fp.Params(algo, rounding, int(alpha[i]), int(gamma[i]), int(eps[i]), int(seeds[i])))
        for i in range(n)
    ]
    for _ in range(steps):
        s = rng.integers(0, ns, n)
        r = rng.integers(-128, 128, n)
        term = rng.random(n) < 0.05
        a, e = vec.step(s, r, term)
        for i, core in enumerate(scalars):
            out = core.step(int(s[i]), int(r[i]), bool(term[i]))
            assert (None if a[i] < 0 else (int(a[i]), bool(e[i]))) == out
    for i, core in enumerate(scalars):
        assert vec.q[i].tobytes() == core.table_bytes()


def test_vectorised_learner_matches_c_on_the_brick_shape() -> None:
    n = 8
    vec = VecQCore(n, 24, 9, fp.QLEARN, fp.ROUND_FLOOR, 115, 128, 38, np.arange(n) + 100)
    cores = [CCore(24, 9, fp.Params(fp.QLEARN, fp.ROUND_FLOOR, 115, 128, 38, 100 + i)) for i in range(n)]
    rng = np.random.default_rng(5)
    for _ in range(2000):
        s, r = rng.integers(0, 24, n), rng.integers(-5, 6, n)
        a, _ = vec.step(s, r)
        for i, c in enumerate(cores):
            assert c.step(int(s[i]), int(r[i]))[0] == a[i]
    assert all(vec.q[i].tobytes() == c.table_bytes() for i, c in enumerate(cores))
