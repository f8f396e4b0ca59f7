"""Corners of the fixed-point core, checked on the C build (and the mirror
where it matters): saturation, ties, extreme rates, refused input."""

from __future__ import annotations

import pytest

from brickrl.core import fixedpoint as fp
from brickrl.core.corelib import CCore
from brickrl.core.mirror import QCore

CORES = [CCore, QCore]


def params(**kw: int) -> fp.Params:
    base = {
        "algo": fp.QLEARN,
        "rounding": fp.ROUND_FLOOR,
        "alpha": 128,
        "gamma": 128,
        "epsilon": 0,
        "seed": 7,
    }
    return fp.Params(**(base | kw))


@pytest.mark.parametrize("core", CORES)
def test_saturates_at_both_ends_without_wrapping(core) -> None:  # type: ignore[no-untyped-def]
    c = core(2, 2, params(alpha=255))
    c.load_table(bytes([127, 127, 127, 127]))
    for _ in range(50):
        c.update(0, 0, 127, 1, 0)
    assert c.table_bytes()[0] == 127
    c.load_table(bytes([0x80] * 4))
    for _ in range(50):
        c.update(0, 0, -128, 1, 0)
    assert c.table_bytes()[0] == 0x80  # -128 stays -128, never wraps to +127


@pytest.mark.parametrize("core", CORES)
def test_ties_are_broken_uniformly_and_a_single_best_always_wins(core) -> None:  # type: ignore[no-untyped-def]
    c = core(3, 9, params())
    c.load_table(bytes([5] * 27))
    counts = [0] * 9
    for _ in range(9000):
        a, explored = c.select(1)
        assert not explored
        counts[a] += 1
    assert all(800 < n < 1200 for n in counts), counts
    c.load_table(bytes([5] * 4 + [9, 1, 9] + [5] * 20))
    picks = {c.select(0)[0] for _ in range(200)}
    assert picks == {4, 6}  # only the two best, both used
    assert c.greedy(0) == 4  # the displayed greedy action is the first best
    c.load_table(bytes([5] * 4 + [9] + [5] * 22))
    assert all(c.select(0) == (4, False) for _ in range(100))


@pytest.mark.parametrize("core", CORES)
def test_alpha_zero_never_changes_the_table(core) -> None:  # type: ignore[no-untyped-def]
    for rounding in range(3):
        c = core(4, 3, params(alpha=0, rounding=rounding, epsilon=128))
        before = bytes(range(12))
        c.load_table(before)
        for i in range(200):
            c.step(i % 4, (-1) ** i * (i % 100), i % 17 == 0)
        assert c.table_bytes() == before


@pytest.mark.parametrize("core", CORES)
def test_alpha_max_moves_almost_all_the_way(core) -> None:  # type: ignore[no-untyped-def]
    c = core(2, 1, params(alpha=255))
    c.update(0, 0, 100, 1, 0, True)
    assert c.table_bytes()[0] == 99  # floor(255/256 * 100)


@pytest.mark.parametrize("core", CORES)
def test_epsilon_zero_is_greedy_and_max_nearly_always_explores(core) -> None:  # type: ignore[no-untyped-def]
    c = core(1, 9, params(epsilon=0))
    c.load_table(bytes([0, 0, 3, 0, 0, 0, 0, 0, 0]))  # a single best: no tie draw
    assert all(c.select(0) == (2, False) for _ in range(2000))
    c.set_params(params(epsilon=255))
    picks = [c.select(0) for _ in range(4000)]
    explored = sum(e for _, e in picks)
    assert explored > 3900
    assert {a for a, _ in picks} == set(range(9))


@pytest.mark.parametrize("core", CORES)
def test_half_up_rounding_swallows_minus_one_and_floor_does_not(core) -> None:  # type: ignore[no-untyped-def]
    half = core(2, 1, params(rounding=fp.ROUND_HALF_UP))
    half.update(0, 0, -1, 1, 0, True)
    floor = core(2, 1, params(rounding=fp.ROUND_FLOOR))
    floor.update(0, 0, -1, 1, 0, True)
    assert half.table_bytes()[0] == 0
    assert floor.table_bytes()[0] == 0xFF


@pytest.mark.parametrize("core", CORES)
def test_stochastic_rounding_is_unbiased_on_average(core) -> None:  # type: ignore[no-untyped-def]
    # alpha 1/8 of a +3 delta is 0.375 LSB: floor always gives 0.
    ups = 0
    c = core(2, 1, params(alpha=32, rounding=fp.ROUND_STOCHASTIC))
    for _ in range(4000):
        c.load_table(b"\x00\x00")
        c.update(0, 0, 3, 1, 0, True)
        ups += c.table_bytes()[0]
    assert 0.33 < ups / 4000 < 0.42


@pytest.mark.parametrize("core", CORES)
def test_seed_rule_ignores_gamma(core) -> None:  # type: ignore[no-untyped-def]
    seed = core(2, 1, params(algo=fp.SEED, gamma=0))
    seed.load_table(bytes([0, 100]))
    seed.update(0, 0, 0, 1, 0)
    q = core(2, 1, params(algo=fp.QLEARN, gamma=0))
    q.load_table(bytes([0, 100]))
    q.update(0, 0, 0, 1, 0)
    assert seed.table_bytes()[0] == 50 and q.table_bytes()[0] == 0


@pytest.mark.parametrize("core", CORES)
def test_sarsa_bootstraps_on_the_given_next_action(core) -> None:  # type: ignore[no-untyped-def]
    c = core(2, 2, params(algo=fp.SARSA))
    c.load_table(bytes([0, 0, 100, 20]))
    c.update(0, 0, 0, 1, 1)
    assert c.table_bytes()[0] == 10  # half of Q(1, 1) = 20, not of max 100


@pytest.mark.parametrize("core", CORES)
@pytest.mark.parametrize(
    "call, code",
    [
        (lambda c: c.select(24), fp.E_STATE),
        (lambda c: c.select(255), fp.E_STATE),
        (lambda c: c.step(24, 0), fp.E_STATE),
        (lambda c: c.update(24, 0, 1, 0, 0), fp.E_STATE),
        (lambda c: c.update(0, 0, 1, 30, 0), fp.E_STATE),
        (lambda c: c.update(0, 9, 1, 0, 0), fp.E_ACTION),
        (lambda c: c.update(0, 0, 1, 0, 200), fp.E_ACTION),
        (lambda c: c.set_params(params(algo=3)), fp.E_PARAM),
        (lambda c: c.set_params(params(rounding=3)), fp.E_PARAM),
        (lambda c: c.set_params(params(gamma=129)), fp.E_PARAM),
    ],
)
def test_bad_input_is_refused_and_changes_nothing(core, call, code) -> None:  # type: ignore[no-untyped-def]
    c, twin = core(24, 9, params(epsilon=100)), core(24, 9, params(epsilon=100))
    table = bytes((i * 37) & 0xFF for i in range(216))
    c.load_table(table)
    twin.load_table(table)
    c.step(3, 0)
    twin.step(3, 0)
    with pytest.raises(fp.CoreError) as err:
        call(c)
    assert err.value.code == code
    assert c.table_bytes() == table
    # Same PRNG position and previous transition: the streams stay in step.
    for i in range(50):
        assert c.step(i % 24, i % 5 - 2) == twin.step(i % 24, i % 5 - 2)
    assert c.table_bytes() == twin.table_bytes()


@pytest.mark.parametrize("core", CORES)
def test_bad_shapes_are_refused(core) -> None:  # type: ignore[no-untyped-def]
    for ns, na in [(0, 9), (24, 0)]:
        with pytest.raises(fp.CoreError) as err:
            core(ns, na, params())
        assert err.value.code == fp.E_SHAPE
    with pytest.raises(fp.CoreError):
        core(24, 9, params()).load_table(bytes(215))
