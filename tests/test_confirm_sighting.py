"""ConfirmSighting: a door seen from its approach pose passes at once; a door that is not there fails in 2 s."""

from __future__ import annotations

import py_trees
import pytest
from py_trees.common import Status

from reasonnav.behaviors.confirm_sighting import ConfirmSighting
from reasonnav.perception.landmarks import Landmark
from reasonnav.trees.harness import SimHarness


@pytest.fixture()
def harness():
    # Facing door 103 of the small world from its corridor (as after the door skill's approach).
    h = SimHarness("small", start=(8.0, 1.0, 90.0))
    yield h
    h.close()


def test_a_door_in_view_is_confirmed_at_once(harness: SimHarness) -> None:
    harness.look(1.5)
    door = harness.nearest("door", (8.5, 2.5), 1.0)
    assert door is not None
    leaf = ConfirmSighting()
    t0 = harness.robot.clock()
    assert harness.run(leaf, max_time=5.0, landmark=door.id) == Status.SUCCESS
    print(py_trees.display.unicode_tree(leaf, show_status=True), leaf.feedback_message)
    assert harness.robot.clock() - t0 < 0.5


def test_a_door_that_is_not_there_fails_after_the_wait(harness: SimHarness) -> None:
    # A "door" the detector once reported on the wall behind the robot (a wall panel).
    ghost = Landmark(id=harness.bank.new_id("door"), category="door", position=(8.0, -0.2, 1.0), floor=1,
                     last_seen=0.0, hits=3)
    harness.bank.upsert(ghost)
    harness.look(1.5)
    leaf = ConfirmSighting(seconds=2.0)
    t0 = harness.robot.clock()
    assert harness.run(leaf, max_time=5.0, landmark=ghost.id) == Status.FAILURE
    print(leaf.feedback_message)
    assert 1.9 <= harness.robot.clock() - t0 <= 2.5
    assert "false detection" in leaf.feedback_message
    # Seen many times on the way in: not questioned, whatever the last frames showed.
    harness.bank.get(ghost.id).hits = 20
    assert harness.run(ConfirmSighting(seconds=2.0), max_time=5.0, landmark=ghost.id) == Status.SUCCESS


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="seconds"):
        ConfirmSighting(seconds=-1.0)
