"""The bars a learned table is held against (training/evaluation.baseline_scores):
each does what it says, on starts none of them was tuned on."""

from __future__ import annotations

import numpy as np

from brickrl.tasks.brains import BraitenbergBrain, HobbyistBrain, RandomBrain
from brickrl.training import evaluation as ev
from brickrl_sim.lightroom import load_room
from brickrl_sim.lightroom.world import Sense

STARTS = 100
SEED = 4242  # neither the validation (3000) nor the test starts (5000)


def test_the_hand_written_controller_escapes_where_crossed_wiring_sticks() -> None:
    room = load_room("default")  # a box between many starts and the lamp
    hand = ev.run_starts(HobbyistBrain(STARTS), room, STARTS, SEED)[0].success_rate
    brait = ev.run_starts(BraitenbergBrain(STARTS), room, STARTS, SEED)[0].success_rate
    rand = ev.run_starts(RandomBrain(STARTS, 1), room, STARTS, SEED)[0].success_rate

    class NoEscape(HobbyistBrain):
        BACK_STEPS = TURN_STEPS = 0

    stuck = ev.run_starts(NoEscape(STARTS), room, STARTS, SEED)[0].success_rate
    assert hand >= 0.9 and hand > brait + 0.2 and hand > rand + 0.5, (hand, brait, rand)
    assert stuck < hand - 0.3, (stuck, hand)  # the bump-and-turn is what gets it round the box


def test_the_escape_backs_off_then_turns_each_bump_the_other_way() -> None:
    brain = HobbyistBrain(1)
    calm = Sense(np.array([50]), np.array([50]), np.array([0]), np.array([0]))
    bump = Sense(np.array([50]), np.array([50]), np.array([1]), np.array([0]))
    no = np.array([False])
    seen = [brain.decide(bump, no)] + [brain.decide(calm, no) for _ in range(9)]
    modes = [(int(a[0]), int(c[0])) for a, c in seen]
    back, fwd, bwd = 1, 0, 1
    assert modes[: brain.BACK_STEPS] == [(back, back)] * brain.BACK_STEPS
    turn = modes[brain.BACK_STEPS : brain.BACK_STEPS + brain.TURN_STEPS]
    assert len(set(turn)) == 1 and turn[0] in ((fwd, bwd), (bwd, fwd))
    assert modes[brain.BACK_STEPS + brain.TURN_STEPS] == (fwd, fwd)  # seeking again, the sides equal
    again = [brain.decide(bump, no)] + [brain.decide(calm, no) for _ in range(brain.BACK_STEPS + 1)]
    assert (int(again[-1][0][0]), int(again[-1][1][0])) == turn[0][::-1]  # the other way this time


def test_with_several_lamps_each_start_names_the_lamp_it_reached() -> None:
    room = load_room("two_lamps")
    s = ev.run_starts(HobbyistBrain(STARTS), room, STARTS, SEED)[0]
    assert len(s.lamps) == 2 and sum(s.lamps) == round(s.success_rate * STARTS)
    assert min(s.lamps) > 0  # starts all over the room: each lamp is someone's nearest
    one = ev.run_starts(HobbyistBrain(STARTS), load_room("default"), STARTS, SEED)[0]
    assert one.lamps == (round(one.success_rate * STARTS),)
    assert s.as_dict()["lamps"] == list(s.lamps)
