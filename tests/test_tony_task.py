"""The Tony Tank task in C (state encoder, reward, motors) against its
Python twin, and the RCX's sensor scaling against brickOS's formula."""

from __future__ import annotations

import ctypes

from hypothesis import given, settings
from hypothesis import strategies as st

from brickrl.core.corelib import CTonySense, lib
from brickrl.tasks import tony

sense_st = st.tuples(st.integers(0, 100), st.integers(0, 100), st.booleans(), st.booleans())


@settings(max_examples=200, deadline=None)
@given(tol=st.integers(0, 20), seq=st.lists(st.tuples(sense_st, st.integers(0, 8)), min_size=1, max_size=60))
def test_c_task_matches_python(tol: int, seq: list) -> None:
    so = lib()
    task = ctypes.create_string_buffer(so.tony_task_size())
    so.tony_init(task, tol)
    py = tony.TonyTask(tol)
    r = ctypes.c_int8()
    ma, mc = ctypes.c_uint8(), ctypes.c_uint8()
    for (left, right, f, b), action in seq:
        s = so.tony_observe(task, CTonySense(left, right, f, b), r)
        assert (s, r.value) == py.observe(tony.Sense(left, right, f, b))
        assert 0 <= s < tony.STATES
        so.tony_act(task, action)
        py.act(action)
        so.tony_motors(action, ma, mc)
        assert (ma.value, mc.value) == tony.motors(action)


def test_state_layout_and_rewards() -> None:
    k = tony.REWARD_SCALE
    t = tony.TonyTask(3)
    assert t.observe(tony.Sense(50, 40)) == (0 * 8, 0)  # left brighter, first reading: no reward
    assert t.observe(tony.Sense(50, 60, front=True)) == (1 * 8 + 4, (10 - 2) * k)
    assert t.observe(tony.Sense(52, 50, rear=True)) == (2 * 8 + 2, (-4 - 2) * k)  # within tolerance
    for _ in range(5):
        t.act(4)
    assert t.observe(tony.Sense(51, 51)) == (2 * 8 + 1, 0)  # 5 in a row: state bit, no penalty yet
    t.act(4)
    assert t.observe(tony.Sense(51, 51)) == (2 * 8 + 1, -3 * k)  # 6 in a row: penalty
    t.act(0)
    assert t.observe(tony.Sense(51, 51)) == (2 * 8, 0)
    assert tony.TonyTask(3).observe(tony.Sense(0, 0)) == (16, 0)
    t = tony.TonyTask(3)
    t.observe(tony.Sense(0, 0))
    assert t.observe(tony.Sense(100, 100))[1] == 127  # 400 saturates


def test_names() -> None:
    assert tony.state_name(0) == "L>R front-free rear-free no-repeat"
    assert tony.state_name(23) == "L=R front-hit rear-hit repeat"
    assert tony.action_name(2) == "A:fwd C:stop"
    assert tony.motors(9) == (tony.STOP, tony.STOP)


def test_bad_action_index_stops_the_motors_in_c() -> None:
    ma, mc = ctypes.c_uint8(), ctypes.c_uint8()
    lib().tony_motors(200, ma, mc)
    assert (ma.value, mc.value) == (tony.STOP, tony.STOP)


def test_rcx_light_scaling_matches_brickos_light_macro() -> None:
    so = lib()
    for raw in range(1024):
        want = max(0, min(100, 147 - raw // 7))
        assert so.rcx_light_pct(raw) == want, raw
    assert so.rcx_light_pct(0xFFFF) == max(0, 147 - 1023 // 7)
    assert so.rcx_touch_closed(20) == 1
    assert so.rcx_touch_closed(0x5080 >> 6) == 0  # brightest white is still light, not touch


@settings(max_examples=60, deadline=None)
@given(
    tol=st.integers(0, 10),
    seq=st.lists(st.tuples(sense_st, st.integers(0, 8), st.booleans()), min_size=1, max_size=80),
)
def test_vectorised_task_matches_the_scalar_one(tol: int, seq: list) -> None:
    import numpy as np

    from brickrl.tasks.tony_vec import VecTonyTask

    vec, py = VecTonyTask(1, tol), tony.TonyTask(tol)
    for (left, right, f, b), action, fresh in seq:
        if fresh:
            vec.new_episode(np.array([True]))
            py = tony.TonyTask(tol)
        s, r = vec.observe(np.array([left]), np.array([right]), np.array([int(f)]), np.array([int(b)]))
        assert (int(s[0]), int(r[0])) == py.observe(tony.Sense(left, right, f, b))
        vec.act(np.array([action]))
        py.act(action)
