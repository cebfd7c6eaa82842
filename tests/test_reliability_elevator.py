"""The elevator skill failing half-way in the pybullet two-floor world must leave the robot where the
tree can go on: out of the car, doors opened again, the ride recorded as failed with its reason.

Before the clean-up existed, a ride whose floor was never pressed ended with the robot inside the
closed car (every later approach: "no path").
"""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.elevator_moves import IN_CAR
from reasonnav.eplog import recovery_counts
from reasonnav.skills.elevator import create_elevator_subtree
from reasonnav.trees.config import TreeConfig
from reasonnav.trees.harness import SimHarness

CAR_X_MIN = 12.2
"""The two_floor car's western edge (its door faces west onto the corridor)."""


def _harness(**sim: object) -> SimHarness:
    h = SimHarness("two_floor", start=(9.8, 0.8, 0.0), goal="204", config=TreeConfig(door_wait_timeout=20.0))
    for k, v in sim.items():
        setattr(h.robot.config, k, v)
    return h


def test_a_ride_nobody_presses_ends_with_the_robot_out_of_the_car() -> None:
    h = _harness(elevator_helper=False)  # alone in the car: "press floor 2, please" goes unanswered
    try:
        h.look(2.0)
        lift = h.nearest("elevator", (12.0, 1.2), 1.5)
        assert lift is not None
        tree = create_elevator_subtree(h.config)
        entered = {"seen": False}

        def watch() -> bool:
            entered["seen"] = entered["seen"] or h.robot.truth_pose().x > CAR_X_MIN + 0.3
            return False

        status = h.run(tree, max_time=200.0, landmark=lift.id, until=watch)
        print(py_trees.display.unicode_tree(tree, show_status=True))
        assert entered["seen"], "the robot never got into the car: the test did not fail the ride half-way"
        assert status == Status.FAILURE
        assert h.robot.floor() == 1
        assert h.robot.truth_pose().x < CAR_X_MIN - 0.2, h.robot.truth_pose()  # out of the car
        (rec,) = h.log.of_kind("elevator_ride_failed")
        assert rec["still_in_car"] is False and rec["floor"] == 1
        assert "door" in rec["reason"].lower() or "time" in rec["reason"].lower(), rec
        assert any(p.get("why") == "leave the car after a failed ride" and p["pressed"] for p in h.log.of_kind("press"))
        assert py_trees.blackboard.Blackboard.get(f"{keys.NAMESPACE}/{IN_CAR}") is False
        assert "elevator ride failed" in tree.children[1].children[-1].feedback_message
    finally:
        h.close()


def test_a_ride_that_fails_before_the_car_is_recorded_with_its_reason() -> None:
    h = _harness(press_range=0.0)  # the call button cannot be reached
    try:
        h.look(2.0)
        lift = h.nearest("elevator", (12.0, 1.2), 1.5)
        assert lift is not None
        tree = create_elevator_subtree(h.config)
        assert h.run(tree, max_time=60.0, landmark=lift.id) == Status.FAILURE
        (rec,) = h.log.of_kind("elevator_ride_failed")
        assert "call" in rec["reason"] and rec["still_in_car"] is False
        assert h.robot.truth_pose().x < CAR_X_MIN
    finally:
        h.close()


def test_a_call_button_out_of_reach_from_the_stand_off_pose_is_pressed_after_stepping_up() -> None:
    # d21 (development split): the approach stopped 1.2 m from the door, the panel 0.8 m beside it
    # was 1.53 m away (reach 1.5 m) and the whole ride failed. With a 1.0 m reach, the panel is out
    # of reach from where the approach stops here (1.08 m) but not from 0.6 m before the door (0.97 m).
    h = _harness(press_range=1.0)
    try:
        h.look(2.0)
        lift = h.nearest("elevator", (12.0, 1.2), 1.5)
        assert lift is not None
        tree = create_elevator_subtree(h.config)
        assert h.run(tree, max_time=150.0, landmark=lift.id) == Status.SUCCESS
        presses = [r["pressed"] for r in h.log.of_kind("press") if r["button"] == "call"]
        assert presses[0] is False and presses[-1] is True
        assert h.robot.floor() == 2
        # The second press is a counted recovery (result.json, the console, the bench tables).
        assert recovery_counts(h.log.records).get("Press call (recovery)") == 1
    finally:
        h.close()
