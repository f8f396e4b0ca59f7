"""The trace learners in C (qtrace.c, qvalue.c: through the shared library,
the sanitized script runner and the ARM build under qemu-arm) and their
mirror (mirror_trace.py) give the same bytes: values, traces, the list of
live traces, actions. Over 1,000,000 transitions in all, every mode."""

from __future__ import annotations

import random
from dataclasses import replace

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from brickrl.core import fixedpoint as fp
from brickrl.core.mirror import QCore
from brickrl.core.mirror_trace import (
    ACCUMULATE,
    DELTA_MAX,
    REPLACE,
    SARSA_LAMBDA,
    TD_LAMBDA,
    TRACE_ONE,
    WATKINS,
    TraceCore,
    TraceParams,
    ValueCore,
    ValueParams,
    nudge,
)
from brickrl.core.trace_vectors import random_trace_script, random_walk_mirror, run_trace_mirror
from brickrl.core.tracelib import CTraceCore, CValueCore, random_walk
from brickrl.paths import ARM_BUILD, HOST_BUILD
from brickrl.tasks.vectors import run_binary

trace_params_st = st.builds(
    TraceParams,
    algo=st.integers(0, 1),
    rounding=st.integers(0, 2),
    alpha=st.integers(0, 255),
    gamma=st.integers(0, 128),
    epsilon=st.integers(0, 255),
    lam=st.integers(0, 128),
    kind=st.integers(0, 1),
    shift=st.integers(-7, 7),
    seed=st.integers(0, 2**32 - 1),
)
value_params_st = st.builds(
    ValueParams,
    algo=st.integers(0, 2),
    rounding=st.integers(0, 2),
    alpha=st.integers(0, 255),
    gamma=st.integers(0, 128),
    lam=st.integers(0, 128),
    kind=st.integers(0, 1),
    shift=st.integers(-7, 7),
    seed=st.integers(0, 2**32 - 1),
)
reward_st = st.one_of(st.integers(-3, 3), st.integers(-128, 127), st.integers(-32768, 32767))
step_st = st.tuples(st.integers(0, 2**16 - 1), reward_st, st.integers(0, 99))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    ns=st.integers(1, 400),
    na=st.integers(1, 9),
    cap=st.integers(1, 40),
    params=trace_params_st,
    fill=st.sampled_from([-128, -1, 0, 1, 127]),
    hot=st.integers(1, 12),
    steps=st.lists(step_st, min_size=1, max_size=800),
)
def test_control_stream_identical(ns, na, cap, params, fill, hot, steps) -> None:  # type: ignore[no-untyped-def]
    c, m = CTraceCore(ns, na, cap, params), TraceCore(ns, na, cap, params)
    start = bytes([fill & 0xFF]) * (ns * na)
    c.load_table(start)
    m.load_table(start)
    for raw_s, r, k in steps:
        s = raw_s % min(ns, hot * 7 + 1) if k >= 20 else raw_s % (ns + 1)  # revisits, and some out of range
        if k < 2:
            c.episode_start()
            m.episode_start()
        try:
            got = c.step(s, r, k < 6)
        except fp.CoreError as e:
            with pytest.raises(fp.CoreError) as want:
                m.step(s, r, k < 6)
            assert want.value.code == e.code
            continue
        assert got == m.step(s, r, k < 6)
    assert c.table_bytes() == m.table_bytes()
    assert c.trace_bytes() == m.trace_bytes()


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    ns=st.integers(1, 400),
    cap=st.integers(1, 40),
    ep_cap=st.sampled_from([1, 4, 64, 1000]),
    params=value_params_st,
    fill=st.sampled_from([-128, 0, 32, 127]),
    steps=st.lists(step_st, min_size=1, max_size=800),
)
def test_value_stream_identical(ns, cap, ep_cap, params, fill, steps) -> None:  # type: ignore[no-untyped-def]
    c, m = CValueCore(ns, params, cap, ep_cap), ValueCore(ns, params, cap, ep_cap)
    c.fill(fill)
    m.fill(fill)
    for raw_s, r, k in steps:
        s = raw_s % (ns + 1)
        if k < 2:
            c.episode_start()
            m.episode_start()
        try:
            c.step(s, r, k < 8)
        except fp.CoreError as e:
            with pytest.raises(fp.CoreError) as want:
                m.step(s, r, k < 8)
            assert want.value.code == e.code
            continue
        m.step(s, r, k < 8)
    assert c.table_bytes() == m.table_bytes()
    assert c.trace_bytes() == m.trace_bytes()


def test_one_million_transitions_through_sanitized_runner() -> None:
    """Random sessions, half of them on the corners, through the ASan+UBSan build."""
    rng = random.Random(20261215)
    total = 0
    tracerun = HOST_BUILD / "tracerun"
    for i in range(100):
        script, n = random_trace_script(rng, 10_000, edge=i % 2 == 1)
        total += n
        assert run_binary([tracerun], script) == run_trace_mirror(script), f"script {i} differs"
    assert total >= 1_000_000


def test_arm_build_gives_identical_bytes() -> None:
    rng = random.Random(8)
    total = 0
    for i in range(10):
        script, n = random_trace_script(rng, 4_000, edge=i % 2 == 1)
        arm = run_binary(["qemu-arm", ARM_BUILD / "tracerun.elf"], script)
        assert arm == run_binary([HOST_BUILD / "tracerun"], script) == run_trace_mirror(script)
        assert arm.count("tdump") >= 1
        total += n


@pytest.mark.parametrize("algo", [0, 1, 2])
def test_random_walk_batch_matches_the_mirror(algo: int) -> None:
    p = ValueParams(algo=algo, alpha=26, lam=115, shift=6, seed=5)
    got = random_walk(p, 5, 32, 0, 1, 20, 77)
    assert got.tolist() == random_walk_mirror(p, 5, 32, 0, 1, 20, 77)
    got = random_walk(p, 19, 0, -1, 1, 5, 78)
    assert got.tolist() == random_walk_mirror(p, 19, 0, -1, 1, 5, 78)


@pytest.mark.parametrize("rounding", [fp.ROUND_FLOOR, fp.ROUND_HALF_UP])
def test_sarsa_lambda_zero_is_the_one_step_core(rounding: int) -> None:
    """At lambda 0 a trace lives one step: SARSA(0) is qcore's SARSA, byte for
    byte, for the roundings that draw nothing (int8 rewards, scale 1)."""
    rng = random.Random(rounding)
    for _ in range(20):
        ns, na = rng.randint(1, 30), rng.randint(1, 9)
        alpha, gamma, eps = rng.randint(0, 255), rng.randint(0, 128), rng.randint(0, 255)
        seed = rng.randint(1, 99)
        one = QCore(ns, na, fp.Params(fp.SARSA, rounding, alpha, gamma, eps, seed))
        tr = TraceCore(ns, na, 4, TraceParams(SARSA_LAMBDA, rounding, alpha, gamma, eps, 0, REPLACE, 0, seed))
        for _ in range(300):
            s, r, t = rng.randrange(ns), rng.randint(-128, 127), rng.random() < 0.05
            assert one.step(s, r, t) == tr.step(s, r, t)
        assert one.table_bytes() == tr.table_bytes()


def test_watkins_cuts_traces_after_an_exploratory_action() -> None:
    seen = set()
    for seed in range(1, 40):
        p = TraceParams(WATKINS, fp.ROUND_FLOOR, 128, 128, 0, 128, ACCUMULATE, 0, seed)
        m = TraceCore(4, 2, 8, p)
        m.load_table(bytes([0, 10, 0, 10, 0, 10, 0, 10]))  # action 1 is greedy everywhere
        assert m.step(0, 0) == (1, False)
        assert m.step(1, 0) == (1, False)
        assert m.t.active == [1]  # gamma * lambda = 1: the trace of (0, 1) lives on
        m.p = replace(m.p, epsilon=255)  # explore from now on, traces kept
        a, explored = m.step(2, 0)  # type: ignore[misc]
        assert explored
        if a == 0:  # not greedy: every trace is cut
            assert m.t.active == [] and m.trace_bytes() == bytes(8)
        else:  # greedy though drawn: both traces live on
            assert m.t.active == [1, 3]
        seen.add(a)
    assert seen == {0, 1}


def test_trace_list_is_bounded_and_holds_the_strongest() -> None:
    p = TraceParams(SARSA_LAMBDA, fp.ROUND_FLOOR, alpha=0, gamma=128, epsilon=255, lam=128, kind=REPLACE)
    m = TraceCore(50, 1, 5, p)
    for s in range(50):
        m.step(s, 0)
        assert len(m.t.active) <= 5
        assert sum(1 for e in m.t.trace if e) == len(m.t.active)
    assert all(m.t.trace[c] == TRACE_ONE for c in m.t.active)


def test_nudge_rounds_like_the_spec() -> None:
    # alpha 1/2, delta 1 LSB (128), trace 1: +0.5 LSB: floor 0, half-up 1
    assert nudge(0, 128, 128, TRACE_ONE, fp.ROUND_FLOOR, 0) == 0
    assert nudge(0, 128, 128, TRACE_ONE, fp.ROUND_HALF_UP, 0) == 1
    assert nudge(0, -128, 128, TRACE_ONE, fp.ROUND_FLOOR, 0) == -1
    assert nudge(100, DELTA_MAX, 255, 255, fp.ROUND_FLOOR, 0) == 127
    assert nudge(-100, -DELTA_MAX, 255, 255, fp.ROUND_FLOOR, 0) == -128
    # the ball in a cup's +1000 at shift -3 is 125 LSB
    v = ValueCore(2, ValueParams(TD_LAMBDA, fp.ROUND_FLOOR, 255, 128, 0, REPLACE, -3), cap=2)
    v.step(0, 0)
    v.step(1, 1000, True)
    assert v.v[0] == (1000 * 16 * 255 * 64) >> 21


def _rcx_sizes(obj) -> tuple[int, int, int]:  # type: ignore[no-untyped-def]
    import subprocess

    out = subprocess.run(["h8300-hms-size", str(obj)], capture_output=True, text=True, check=True).stdout
    text, data, bss = (int(x) for x in out.splitlines()[1].split()[:3])
    return text, data, bss


def _nm(*args: str) -> str:
    import subprocess

    return subprocess.run(["h8300-hms-nm", *args], capture_output=True, text=True, check=True).stdout


def test_rcx_qlambda_program_links_within_budget_and_tony_links_no_trace(rcx_build) -> None:  # type: ignore[no-untyped-def]
    text, data, bss = _rcx_sizes(rcx_build / "tonyql.dc1")
    assert (rcx_build / "tonyql.lx").stat().st_size > 0
    assert text + data <= 12 * 1024 and text + data + bss + 1024 <= 16 * 1024
    assert _nm("-u", str(rcx_build / "tonyql.dc1")).strip() == ""
    syms = set(_nm(str(rcx_build / "tonyql.dc1")).split())
    assert "_qt_step" in syms and "_qc_step" not in syms
    assert not {"___udivsi3", "___umodsi3", "___modsi3"} & syms
    tony = set(_nm(str(rcx_build / "tonyq.dc1")).split())
    assert not {s for s in tony if s.startswith(("_qt_", "_qv_"))}  # the Tony program links no trace code
    core_text, _, _ = _rcx_sizes(rcx_build / "core.o")
    assert core_text <= 2048


def test_trace_constants_match_the_headers() -> None:
    import re

    from brickrl.core import mirror_trace as mt
    from brickrl.paths import FIRMWARE

    d: dict[str, int] = {}
    for h in ("core/qtrace.h", "core/qvalue.h"):
        text = (FIRMWARE / h).read_text()
        pattern = r"^#define\s+(\w+)\s+\(?(-?(?:0x[0-9A-Fa-f]+|\d+))[uUlL]*\)?"
        for name, value in re.findall(pattern, text, re.M):
            d[name] = int(value, 0)
    expected = {
        "QT_SARSA_LAMBDA": mt.SARSA_LAMBDA,
        "QT_WATKINS": mt.WATKINS,
        "QT_ALGO_COUNT": len(mt.TRACE_ALGO_NAMES),
        "QT_ACCUMULATE": mt.ACCUMULATE,
        "QT_REPLACE": mt.REPLACE,
        "QT_KIND_COUNT": len(mt.KIND_NAMES),
        "QT_TRACE_ONE": mt.TRACE_ONE,
        "QT_LAMBDA_ONE": mt.LAMBDA_ONE,
        "QT_SHIFT_MIN": mt.SHIFT_MIN,
        "QT_SHIFT_MAX": mt.SHIFT_MAX,
        "QT_DELTA_MAX": mt.DELTA_MAX,
        "QT_E_FULL": mt.E_FULL,
        "QV_TD0": mt.TD0,
        "QV_MC": mt.MC,
        "QV_TDLAMBDA": mt.TD_LAMBDA,
        "QV_ALGO_COUNT": len(mt.VALUE_ALGO_NAMES),
    }
    assert {k: d[k] for k in expected} == expected


def test_rcx_qlambda_program_stack_fits_with_room(rcx_build) -> None:  # type: ignore[no-untyped-def]
    """No IR link, so no packet handler: main's deepest path alone, kernel call included."""
    from bench import rcx_stack

    dc1 = rcx_build / "tonyql.dc1"
    addr = {p[2]: int(p[0], 16) for p in (ln.split() for ln in _nm(str(dc1)).splitlines()) if len(p) == 3}
    import subprocess

    cmd = ["h8300-hms-objdump", "-d", str(dc1)]
    dis = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    funcs = rcx_stack.parse(dis, addr["___text"], addr["___text_end"])
    worst, path = rcx_stack.worst(funcs, "_main")
    assert "_qt_traces_apply" in path
    from brickrl.brick.brickos_memory import read_lx

    assert worst <= read_lx(dc1.with_suffix(".lx")).stack * 3 // 4, (worst, path)
