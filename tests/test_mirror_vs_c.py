"""The C core (through the shared library and the sanitized vector runner)
and the Python mirror give byte-identical tables and actions."""

from __future__ import annotations

import random

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from brickrl.core import fixedpoint as fp
from brickrl.core.corelib import CCore
from brickrl.core.mirror import QCore
from brickrl.tasks.vectors import random_script, run_binary, run_mirror

params_st = st.builds(
    fp.Params,
    algo=st.integers(0, 2),
    rounding=st.integers(0, 2),
    alpha=st.integers(0, 255),
    gamma=st.integers(0, 128),
    epsilon=st.integers(0, 255),
    seed=st.integers(0, 2**32 - 1),
)
transition_st = st.tuples(st.integers(0, 255), st.integers(-128, 127), st.booleans(), st.integers(0, 99))


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    ns=st.integers(1, 40),
    na=st.integers(1, 12),
    params=params_st,
    steps=st.lists(transition_st, min_size=1, max_size=400),
)
def test_step_stream_identical(ns: int, na: int, params: fp.Params, steps: list) -> None:
    c, m = CCore(ns, na, params), QCore(ns, na, params)
    for raw_s, r, terminal, k in steps:
        s = raw_s % ns
        if k < 3:
            c.episode_start()
            m.episode_start()
        assert c.step(s, r, terminal and k < 10) == m.step(s, r, terminal and k < 10)
    assert c.table_bytes() == m.table_bytes()


@settings(max_examples=150, deadline=None)
@given(
    ns=st.integers(1, 30),
    na=st.integers(1, 10),
    params=params_st,
    fill=st.sampled_from([-128, -127, -1, 0, 1, 126, 127]),
    ops=st.lists(
        st.tuples(
            st.integers(0, 255),
            st.integers(0, 255),
            st.integers(-128, 127),
            st.integers(0, 255),
            st.integers(0, 255),
            st.booleans(),
        ),
        max_size=200,
    ),
)
def test_update_identical_from_saturated_tables(ns, na, params, fill, ops) -> None:  # type: ignore[no-untyped-def]
    c, m = CCore(ns, na, params), QCore(ns, na, params)
    start = bytes([fill & 0xFF]) * (ns * na)
    c.load_table(start)
    m.load_table(start)
    for s, a, r, s2, a2, t in ops:
        args = (s % ns, a % na, r, s2 % ns, a2 % na, t)
        c.update(*args)
        m.update(*args)
        assert c.select(s % ns) == m.select(s % ns)
    assert c.table_bytes() == m.table_bytes()


def test_100k_transitions_through_sanitized_runner(vecrun) -> None:  # type: ignore[no-untyped-def]
    """Random sessions, half of them on the corners, through the ASan+UBSan build."""
    rng = random.Random(20261213)
    total = 0
    for i in range(240):
        n = rng.randint(200, 800)
        script = random_script(rng, n, edge=i % 2 == 0)
        total += n
        assert run_binary([vecrun], script) == run_mirror(script), f"script {i} differs"
    assert total >= 100_000
