"""The RCX's button handling and LCD numbers (port/rcx/rcx_buttons.c), the
pure part of its HAL, compiled for the host."""

from __future__ import annotations

import ctypes

from hypothesis import given, settings
from hypothesis import strategies as st

from brickrl.core.corelib import lib

VIEW, PRGM = 0x04, 0x08
EV_PAUSE, EV_VIEW, EV_RESET, EV_GREEDY = 0x01, 0x02, 0x04, 0x08
HOLD_MS = 2000


class Buttons(ctypes.Structure):
    _fields_ = [("down", ctypes.c_uint8), ("held", ctypes.c_uint8), ("at", ctypes.c_uint16 * 2)]


def _run(presses: list[tuple[int, int]], start_keys: int = 0) -> list[tuple[int, int]]:
    """(time ms, keys down) samples in; the (time, events) that came out."""
    so = lib()
    b = Buttons()
    so.rcx_buttons_init(ctypes.byref(b), start_keys)
    out = []
    for t, keys in presses:
        ev = so.rcx_buttons_poll(ctypes.byref(b), keys, ctypes.c_uint16(t & 0xFFFF))
        if ev:
            out.append((t, ev))
    return out


def _hold(key: int, start: int, ms: int, step: int = 10) -> list[tuple[int, int]]:
    return [(t, key) for t in range(start, start + ms, step)] + [(start + ms, 0)]


def test_prgm_pauses_once_per_press_when_it_comes_up() -> None:
    # on release, not on press: a press may yet become a hold
    presses = [(0, 0), *_hold(PRGM, 10, 500), *_hold(PRGM, 1000, 40)]
    assert _run(presses) == [(510, EV_PAUSE), (1040, EV_PAUSE)]


def test_prgm_held_two_seconds_toggles_greedy_once_and_does_not_pause() -> None:
    events = _run([(0, 0), *_hold(PRGM, 10, 5000), *_hold(PRGM, 6000, 2100)])
    assert events == [(10 + HOLD_MS, EV_GREEDY), (6000 + HOLD_MS, EV_GREEDY)]
    # just under the hold: a pause, no toggle
    assert _run([(0, 0), *_hold(PRGM, 10, HOLD_MS - 10)]) == [(HOLD_MS, EV_PAUSE)]


def test_holding_both_buttons_gives_both_holds_each_once() -> None:
    presses = [(0, 0), *[(t, PRGM | VIEW) for t in range(10, 3000, 10)], (3000, 0)]
    assert _run(presses) == [(10 + HOLD_MS, EV_RESET | EV_GREEDY)]


def test_a_view_hold_while_prgm_is_tapped_keeps_both_meanings() -> None:
    tapped = [(t, VIEW | (PRGM if 500 <= t < 700 else 0)) for t in range(10, 2500, 10)]
    presses = [(0, 0), *tapped, (2500, 0)]
    assert _run(presses) == [(700, EV_PAUSE), (10 + HOLD_MS, EV_RESET)]


def test_short_view_switches_the_view_on_release() -> None:
    assert _run([(0, 0), *_hold(VIEW, 10, 300)]) == [(310, EV_VIEW)]


def test_view_held_two_seconds_resets_once_and_does_not_switch_the_view() -> None:
    events = _run([(0, 0), *_hold(VIEW, 10, 5000)])
    assert events == [(10 + HOLD_MS, EV_RESET)]


def test_a_hold_across_the_16_bit_clock_wrap_still_resets() -> None:
    start = 0xFFFF - 500
    assert _run([(start - 10, 0), *_hold(VIEW, start, 2500)]) == [(start + HOLD_MS, EV_RESET)]


def test_keys_down_when_the_program_starts_are_not_presses() -> None:
    # RUN's press starts the program; a finger still on VIEW is no command
    assert _run(_hold(VIEW, 0, 3000), start_keys=VIEW) == []
    assert _run(_hold(PRGM, 0, 300), start_keys=PRGM) == []
    assert _run(_hold(PRGM, 0, 3000), start_keys=PRGM) == []
    # the next press is one
    assert _run([*_hold(PRGM, 0, 300), *_hold(PRGM, 400, 50)], start_keys=PRGM) == [(450, EV_PAUSE)]


def test_both_buttons_in_one_poll_give_both_events() -> None:
    # both short presses end in the same poll
    assert _run([(0, 0), (5, VIEW), (50, VIEW | PRGM), (100, 0)]) == [(100, EV_PAUSE | EV_VIEW)]


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 23), st.integers(0, 8), st.integers(0, 9999))
def test_lcd_shows_state_and_action_or_the_step_digits(state: int, action: int, digits: int) -> None:
    so = lib()
    assert so.rcx_lcd_number(0, digits, state, action) == state * 100 + action
    assert so.rcx_lcd_number(1, digits, state, action) == digits


@settings(max_examples=100, deadline=None)
@given(st.lists(st.integers(0, 65535), min_size=1, max_size=80))
def test_step_digits_follow_the_step_count_past_the_16_bit_wrap(gaps: list[int]) -> None:
    # hal_show passes every step; gaps up to 65535 steps still come out right
    so = lib()
    digits, last = 0, 0
    for gap in gaps:
        step = last + gap
        if step > 0xFFFFFFFF:
            break
        digits = so.rcx_step_digits(digits, ctypes.c_uint32(last), ctypes.c_uint32(step))
        assert digits == step % 10000, (last, step)
        last = step
