"""ConfirmSighting: a door seen from its approach pose passes at once; a door that is not there fails in 2 s."""

from __future__ import annotations

import py_trees
import pytest
from py_trees.common import Status

from reasonnav.behaviors.confirm_sighting import ConfirmSighting
from reasonnav.eplog import recovery_counts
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
    leaf = ConfirmSighting(seconds=2.0, sweep=0.0)
    t0 = harness.robot.clock()
    assert harness.run(leaf, max_time=5.0, landmark=ghost.id) == Status.FAILURE
    print(leaf.feedback_message)
    assert 1.9 <= harness.robot.clock() - t0 <= 2.5
    assert "false detection" in leaf.feedback_message
    # With the head sweep (the default): 1.5 s more with the head turned, then back where it was.
    leaf = ConfirmSighting(seconds=2.0)
    head = harness.robot.pan_tilt()
    t0 = harness.robot.clock()
    assert harness.run(leaf, max_time=6.0, landmark=ghost.id) == Status.FAILURE
    assert 3.4 <= harness.robot.clock() - t0 <= 4.0
    assert "head turned 17 deg" in leaf.feedback_message
    # The head turn is a retry of the check: it counts among the episode's recoveries.
    assert recovery_counts(harness.log.records) == {"ConfirmSighting (head turn)": 1}
    harness.run(py_trees.behaviours.Running(name="settle"), max_time=1.0)
    assert abs(harness.robot.pan_tilt()[0] - head[0]) < 0.05
    # Seen many times on the way in: not questioned, whatever the last frames showed.
    harness.bank.get(ghost.id).hits = 20
    assert harness.run(ConfirmSighting(seconds=2.0), max_time=5.0, landmark=ghost.id) == Status.SUCCESS


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="seconds"):
        ConfirmSighting(seconds=-1.0)


def test_a_door_whose_plate_is_seen_beside_it_is_confirmed(harness: SimHarness) -> None:
    # From close by a door's box fills the frame and scores low, while its plate is still detected:
    # the plate confirms the door. One 3 m off does not.
    door = Landmark(id=harness.bank.new_id("door"), category="door", position=(8.0, -0.2, 1.0), floor=1,
                    last_seen=0.0, hits=3)
    harness.bank.upsert(door)
    harness.look(1.5)
    far = Landmark(id=harness.bank.new_id("room_label"), category="room_label", position=(11.0, -0.2, 1.4),
                   floor=1, last_seen=harness.robot.clock(), hits=5)
    harness.bank.upsert(far)
    assert harness.run(ConfirmSighting(seconds=2.0), max_time=5.0, landmark=door.id) == Status.FAILURE
    plate = Landmark(id=harness.bank.new_id("room_label"), category="room_label", position=(8.7, -0.2, 1.4),
                     floor=1, last_seen=harness.robot.clock(), hits=5)
    harness.bank.upsert(plate)
    leaf = ConfirmSighting(seconds=2.0)
    assert harness.run(leaf, max_time=5.0, landmark=door.id) == Status.SUCCESS
    assert plate.id in leaf.feedback_message
    assert harness.run(ConfirmSighting(seconds=2.0, plate_radius=0.0), max_time=5.0,
                       landmark=door.id) == Status.FAILURE
