"""The directory skill: a staff name is looked up on the robot clock, chosen by the decision node."""

from __future__ import annotations

import json
from pathlib import Path

import py_trees

from reasonnav.behaviors import keys
from reasonnav.episode import build_agent
from reasonnav.eplog import EpisodeLog
from reasonnav.perception.sim_detector import SimDetector, SimDetectorConfig
from reasonnav.sim.directory import StaffDirectory
from reasonnav.sim.floorplan import Start, load_floorplan
from reasonnav.sim.robot import SimConfig, SimRobot
from reasonnav.skills.directory import LookUpDirectory, create_directory_subtree


def _robot():
    plan = load_floorplan("small")
    robot = SimRobot(plan, SimConfig(), seed=0, start=Start(floor=plan.start.floor, x=7.6, y=1.0, yaw=90.0))
    return plan, robot, SimDetector(robot.world.labels, SimDetectorConfig.default(), seed=0)


def test_lookup_without_a_directory_fails_with_a_reason(tmp_path: Path):
    plan, robot, _ = _robot()
    try:
        tree = create_directory_subtree(None)
        print(py_trees.display.unicode_tree(tree))
        for node in tree.iterate():
            node.setup(robot=robot)
        tree.tick_once()
        leaf = next(n for n in tree.iterate() if isinstance(n, LookUpDirectory))
        assert tree.status == py_trees.common.Status.FAILURE
        assert "no staff directory" in leaf.feedback_message
    finally:
        robot.close()


def test_decision_node_chooses_the_directory_and_the_lookup_runs_on_the_clock(tmp_path: Path):
    plan, robot, detector = _robot()
    try:
        log = EpisodeLog(tmp_path / "log.jsonl", clock=robot.clock)
        directory = StaffDirectory(plan, latency=3.0)
        agent = build_agent(robot, detector=detector, log=log, goal="Dr. Lee", backend_name="offline",
                            time_limit=60.0, decision_latency=2.0, directory=directory)
        bb = agent.blackboard
        assert bb.get(keys.GOAL_ROOM) is None
        assert [lm.category for lm in agent.bank.objects()] == ["directory"]
        t0 = robot.clock()
        for _ in range(200):
            agent.runner.step()
            if bb.get(keys.GOAL_ROOM):
                break
        assert bb.get(keys.GOAL_ROOM) == "103" and bb.get(keys.TARGET_FLOOR) == 1
        agent.runner.shutdown()
        log.close()
        records = [json.loads(line) for line in (tmp_path / "log.jsonl").read_text().splitlines()]
        decision = next(r for r in records if r["kind"] == "decision")
        lookup = next(r for r in records if r["kind"] == "directory")
        assert decision["category"] == "directory" and "staff directory" in decision["reasoning"]
        # On the episode clock: the decision's latency, then the lookup's.
        assert lookup["room"] == "103" and lookup["t"] >= t0 + 2.0 + 3.0 - 0.2
        zone = plan.room("103")[1].zone
        assert agent.bank.get("directory_0").info["note"] == f"Dr. Lee is in room 103, department {zone.capitalize()}."
    finally:
        robot.close()


def test_no_directory_landmark_for_a_room_goal(tmp_path: Path):
    plan, robot, detector = _robot()
    try:
        log = EpisodeLog(tmp_path / "log.jsonl", clock=robot.clock)
        agent = build_agent(robot, detector=detector, log=log, goal="103", goal_room="103",
                            directory=StaffDirectory(plan))
        assert agent.bank.objects() == []
        agent.runner.shutdown()
        log.close()
    finally:
        robot.close()
