"""Each skill failing half-way in a pybullet world must leave the robot where the decision loop can go on.

The skill runs as the decision loop runs it (dispatch on category, ``skill`` record, MarkVisited).
After it, the robot's navigation is not ACTIVE, the head is home, it is neither speaking nor
listening, the failure and its reason are in the episode log, the landmark is visited (never chosen
again) and ChooseLandmark picks another one. The elevator has its own module
(``test_reliability_elevator.py``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import py_trees
import yaml
from py_trees.common import Status

import reasonnav.sim
from reasonnav.behaviors import keys
from reasonnav.behaviors.checks import RecordSkill
from reasonnav.behaviors.choose_landmark import ChooseLandmark, refresh_frontiers
from reasonnav.behaviors.mark_visited import MarkVisited
from reasonnav.behaviors.write_note import NO_ANSWER_NOTE
from reasonnav.trees.config import TreeConfig
from reasonnav.trees.harness import SimHarness
from reasonnav.trees.root import create_dispatch
from reasonnav.types import NavState

SMALL_WORLD = Path(reasonnav.sim.__file__).parent / "worlds" / "small.yaml"


def _small(tmp_path: Path, edit: Any) -> str:
    """sim/worlds/small.yaml with ``edit(plan_dict)`` applied, written to ``tmp_path``."""
    plan = yaml.safe_load((SMALL_WORLD).read_text())
    edit(plan)
    path = tmp_path / "small_edited.yaml"
    path.write_text(yaml.safe_dump(plan))
    return str(path)


def _act(h: SimHarness, landmark: str, xy: tuple[float, float], max_time: float, until: Any = None) -> Any:
    """Run the decision loop's act part (dispatch, record, MarkVisited) on ``landmark``; the dispatch node."""
    dispatch = create_dispatch(h.config)
    run_skill = py_trees.composites.Selector(
        name="Run skill", memory=True,
        children=[
            py_trees.composites.Sequence(name="Skill", memory=True,
                                         children=[dispatch, RecordSkill(name="Record success", success=True)]),
            RecordSkill(name="Record failure", success=False, reason_from=dispatch),
        ],
    )
    act = py_trees.composites.Sequence(name="Act", memory=True, children=[run_skill, MarkVisited()])
    h.bb.set(keys.LANDMARK_XY, xy)
    assert h.run(act, max_time=max_time, landmark=landmark, until=until) == Status.SUCCESS
    for branch in dispatch.children:
        if branch.status != Status.INVALID and branch.children[0].status == Status.SUCCESS:
            print(py_trees.display.unicode_tree(branch, show_status=True))
    return dispatch


def _assert_can_go_on(h: SimHarness, failed: str) -> None:
    """The robot is idle and a next decision chooses another landmark."""
    assert h.robot.navigation_status().state != NavState.ACTIVE, h.robot.navigation_status()
    pan, tilt = h.robot.pan_tilt()
    assert abs(pan) < 0.05 and abs(tilt) < 0.05, ("head left turned", pan, tilt)
    assert not h.robot.speaking()
    assert h.robot.heard() is not None, "still listening"
    choose = ChooseLandmark()
    assert h.run(choose, max_time=10.0) == Status.SUCCESS, choose.feedback_message
    assert h.bb.get(keys.LANDMARK) != failed


def _failed_record(h: SimHarness, skill: str, landmark: str) -> dict:
    (rec,) = [r for r in h.log.of_kind("skill") if r["landmark"] == landmark]
    assert rec["skill"] == skill and rec["success"] is False, rec
    assert rec["reason"], rec
    return rec


def test_door_without_a_label_plate_fails_after_the_approach_and_the_loop_goes_on(tmp_path: Path) -> None:
    def no_plate(plan: dict) -> None:
        plan["floors"][0]["rooms"][0]["label"] = ""  # room 101: a door with no plate

    h = SimHarness(_small(tmp_path, no_plate), start=(0.8, 1.0, 30.0), goal="103")
    try:
        h.look(1.5)
        door = h.nearest("door", (3.0, 2.5), 1.0)
        assert door is not None
        start = h.robot.truth_pose()
        _act(h, door.id, door.xy, max_time=60.0)
        rec = _failed_record(h, "door", door.id)
        assert "room_label" in rec["reason"], rec
        assert h.robot.truth_pose().distance_to(door.xy) < start.distance_to(door.xy)  # approached first
        assert h.bank.get(door.id).visited
        _assert_can_go_on(h, door.id)
    finally:
        h.close()


def test_sign_hidden_behind_a_person_fails_the_reading_and_the_loop_goes_on(tmp_path: Path) -> None:
    def hidden_sign(plan: dict) -> None:
        # The nurse stands right under the sign, between it and every reading pose.
        plan["floors"][0]["npcs"][0].update(pos=[5.75, 1.7], yaw=-90.0)

    h = SimHarness(_small(tmp_path, hidden_sign), start=(3.0, 1.2, 0.0), goal="103")
    try:
        h.look(1.5)
        sign = h.nearest("sign", (5.75, 2.25), 1.2)
        assert sign is not None
        _act(h, sign.id, sign.xy, max_time=60.0)
        rec = _failed_record(h, "sign", sign.id)
        assert "no text found" in rec["reason"], rec
        assert h.bank.get(sign.id).visited
        _assert_can_go_on(h, sign.id)
    finally:
        h.close()


def test_person_who_walks_away_mid_question_gives_a_no_answer_note_and_the_loop_goes_on() -> None:
    h = SimHarness("small", start=(6.0, 1.2, 0.0), goal="101")
    try:
        h.look(1.5)
        nurse = h.nearest("person", (9.0, 1.2), 1.0)
        assert nurse is not None
        gone = {"t": None}

        def walk_away() -> bool:
            if gone["t"] is None and h.robot.speaking():
                h.robot.people.state("N1").present = False  # leaves while the robot asks
                gone["t"] = h.robot.clock()
            return False

        _act(h, nurse.id, nurse.xy, max_time=60.0, until=walk_away)
        assert gone["t"] is not None, "the question was never asked: the test did not fail the skill half-way"
        # The skill's contract: SUCCESS with a note saying nothing was learned (never asked again).
        (rec,) = [r for r in h.log.of_kind("skill") if r["landmark"] == nurse.id]
        assert rec["success"] is True
        assert h.bank.get(nurse.id).info["note"] == NO_ANSWER_NOTE
        assert any(d.get("no_answer") for d in h.log.of_kind("dialogue"))
        assert h.bank.get(nurse.id).visited
        _assert_can_go_on(h, nurse.id)
    finally:
        h.close()


def test_frontier_behind_a_wall_fails_after_driving_and_the_loop_goes_on() -> None:
    # The longest here: about 50 robot seconds of driving and mapping before "no path" (about 15 s CPU).
    h = SimHarness("small", start=(1.0, 1.2, 0.0), config=TreeConfig(nav_retries=0))
    try:
        h.look(1.0)
        assert refresh_frontiers(h.robot, h.bank) > 0
        start = h.robot.truth_pose()
        # A place outside the building: unknown on the robot's map, behind room 101's north wall.
        xy = (3.0, 8.0)
        _act(h, "frontier_unreachable", xy, max_time=90.0)
        rec = _failed_record(h, "frontier", "frontier_unreachable")
        assert "no path" in rec["reason"], rec
        assert h.robot.truth_pose().distance_to((start.x, start.y)) > 1.0  # half-way: it drove first
        assert any(math.dist(v, xy) < 0.1 for v in h.bank.visited_frontiers)
        _assert_can_go_on(h, "frontier_unreachable")
    finally:
        h.close()


def test_frontier_off_the_map_fails_at_once_and_the_loop_goes_on() -> None:
    h = SimHarness("small", start=(1.0, 1.2, 0.0), config=TreeConfig(nav_retries=1))
    try:
        h.look(1.0)
        assert refresh_frontiers(h.robot, h.bank) > 0
        xy = (3.0, 60.0)  # beyond the robot's map: no plan can reach it
        _act(h, "frontier_off_map", xy, max_time=30.0)
        rec = _failed_record(h, "frontier", "frontier_off_map")
        assert "no path" in rec["reason"], rec
        assert any(math.dist(v, xy) < 0.1 for v in h.bank.visited_frontiers)
        _assert_can_go_on(h, "frontier_off_map")
    finally:
        h.close()


def test_directory_that_does_not_list_the_name_fails_with_a_note_and_the_loop_goes_on() -> None:
    from reasonnav.perception.landmarks import Landmark
    from reasonnav.sim.directory import StaffDirectory

    h = SimHarness("small", start=(6.0, 1.2, 0.0), goal="Dr. Nobody")
    try:
        directory = StaffDirectory(h.plan, latency=1.0)
        h.shared = lambda: {**SimHarness.shared(h), "directory": directory}  # type: ignore[method-assign]
        h.look(1.5)  # the nurse is seen: something else to choose
        pose = h.robot.pose()
        h.bank.upsert(Landmark(id="directory_0", category="directory", position=(pose.x, pose.y, 0.0), floor=1))
        _act(h, "directory_0", (pose.x, pose.y), max_time=10.0)
        rec = _failed_record(h, "directory", "directory_0")
        assert "not in the staff directory" in rec["reason"], rec
        assert h.bank.get("directory_0").info["note"] == "Dr. Nobody is not in the staff directory."
        assert h.bb.get(keys.GOAL_ROOM) is None
        assert h.bank.get("directory_0").visited
        _assert_can_go_on(h, "directory_0")
    finally:
        h.close()
