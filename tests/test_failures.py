"""Failure causes from evidence (reasonnav/failures.py), pose error and map IoU, and no t = 0 leaf failure.

The logs here are written by hand in the episode log's format, so each test holds exactly one piece
of evidence; the map evidence uses a robot map made from the true floor plan with obstacles added.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from reasonnav.evaluation import Task
from reasonnav.evaluation import classify_failure as classify_via_evaluation
from reasonnav.failures import agreement, diagnose, episode_metrics
from reasonnav.sim.floorplan import load_floorplan
from reasonnav.sim.layout import free_space

PLAN = load_floorplan("small")  # corridor x 0-12, y 0-2.4; room 104's door opens at (8.5, 0.0)


def _pose(t: float, est: tuple[float, float], true: tuple[float, float] | None = None) -> dict[str, Any]:
    true = true or est
    return {"t": t, "kind": "pose", "x": est[0], "y": est[1], "yaw": 0.0, "floor": 1, "distance": 0.0,
            "truth": [true[0], true[1]]}


def _episode(tmp_path: Path, body: list[dict[str, Any]], end_t: float = 300.0,
             grid: np.ndarray | None = None) -> Path:
    start = {"t": 0.0, "kind": "episode_start", "world": "small", "goal": "104", "goal_room": "104",
             "start": {"x": 1.0, "y": 1.2, "yaw": 0.0}, "floor": 1}
    end = {"t": end_t, "kind": "episode_end", "success": False, "failure_reason": "timeout", "floor": 1}
    log = tmp_path / "episode.jsonl"
    log.write_text("\n".join(json.dumps(r) for r in [start, *body, end]) + "\n", encoding="utf-8")
    if grid is not None:
        np.savez_compressed(tmp_path / "map_final.npz", data=grid, resolution=0.05, origin=ORIGIN, floor=1)
    return log


def _truth_grid() -> tuple[np.ndarray, np.ndarray]:
    mask, origin = free_space(PLAN, 1, resolution=0.05)
    return np.where(mask, 0, 100).astype(np.int8), np.asarray(origin, dtype=float)


TRUE_MAP, ORIGIN = _truth_grid()


def _blocked_at(x: float) -> np.ndarray:
    """The true map with a phantom wall across the corridor at ``x`` (a doorway closed in the map)."""
    grid = TRUE_MAP.copy()
    c = int((x - ORIGIN[0]) / 0.05)
    grid[:, c - 2 : c + 2] = 100
    return grid


def _walk_west_end(n: int = 60) -> list[dict[str, Any]]:
    """The robot stays at the west end of the corridor (far from room 104)."""
    return [_pose(float(i), (1.0 + 0.02 * (i % 10), 1.2)) for i in range(n)]


def _decisions(k: int, x: float = 2.0) -> list[dict[str, Any]]:
    return [{"t": 5.0 + i, "kind": "decision", "landmark": f"frontier_{i}", "category": "frontier",
             "position": [x, 1.2, 0.0], "snapshot": {"0": {"name": "a frontier"}}} for i in range(k)]


def test_pose_error_alone_is_not_a_mapping_failure(tmp_path: Path) -> None:
    # 0.7 m of drift (the old classifier's 0.5 m threshold), nothing else: the decision trace decides.
    poses = [_pose(float(i), (1.0 + 0.02 * i, 1.2), (1.0 + 0.02 * i - 0.7 * i / 59, 1.2)) for i in range(60)]
    log = _episode(tmp_path, poses + _decisions(5), grid=TRUE_MAP)
    d = diagnose(log, PLAN, "104")
    print(d)
    assert "mapping failure" not in d.causes
    assert d.causes[0] == "reasoning failure"
    m = episode_metrics(log, PLAN)
    assert m.pose_error_max == pytest.approx(0.7, abs=0.01)
    assert m.map_iou == pytest.approx(1.0, abs=0.01)


def test_route_closed_in_the_robots_map_is_a_mapping_failure(tmp_path: Path) -> None:
    log = _episode(tmp_path, _walk_west_end() + _decisions(5), grid=_blocked_at(6.0))
    d = diagnose(log, PLAN, "104")
    print(d)
    assert d.causes[0] == "mapping failure"
    assert any("closed in the robot's map but open in truth" in e for e in d.evidence)
    assert episode_metrics(log, PLAN).map_iou < 1.0
    # The same episode with a true map: no mapping failure.
    log = _episode(tmp_path, _walk_west_end() + _decisions(5), grid=TRUE_MAP)
    assert "mapping failure" not in diagnose(log, PLAN, "104").causes


def test_plan_failed_on_a_map_artefact(tmp_path: Path) -> None:
    # Goal 101 (west, its route open); plans east fail on a phantom wall at x = 6.
    fails = [{"t": 20.0 + i, "kind": "leaf_failure", "leaf": "Approach", "reason": "no path",
              "goal": {"x": 10.0, "y": 1.2, "yaw": 0.0}} for i in range(3)]
    log = _episode(tmp_path, _walk_west_end() + _decisions(5) + fails, grid=_blocked_at(6.0))
    d = diagnose(log, PLAN, "101")
    print(d)
    assert "mapping failure" in d.causes
    assert any("plan(s) failed on obstacles" in e for e in d.evidence)
    # With a true map, the same three failures are the planner's / controller's.
    log = _episode(tmp_path, _walk_west_end() + _decisions(5) + fails, grid=TRUE_MAP)
    d = diagnose(log, PLAN, "101")
    assert "mapping failure" not in d.causes and "planner/controller failure" in d.causes


def test_goal_door_seen_but_mislocated(tmp_path: Path) -> None:
    seen = {"t": 30.0, "kind": "decision", "landmark": "door_3", "category": "door", "position": [10.3, 0.3, 1.4],
            "snapshot": {}}
    log = _episode(tmp_path, _walk_west_end() + [seen])
    d = diagnose(log, PLAN, "104")
    assert d.causes[0] == "mapping failure" and "mislocated by 1.8 m" in d.evidence[0]


def test_detection_missed_when_the_robot_passed_the_goal_door(tmp_path: Path) -> None:
    there = [_pose(float(i), (1.0 + 0.2 * i, 1.2)) for i in range(40)]  # east to x = 8.8, past 104's door
    back = [_pose(40.0 + i, (8.8 - 0.2 * i, 1.2)) for i in range(39)]  # and back west
    d = diagnose(_episode(tmp_path, there + back + _decisions(5)), PLAN, "104")
    assert d.causes[0] == "detection missed"


def test_reading_the_goal_is_not_a_missed_detection(tmp_path: Path) -> None:
    there = [_pose(float(i), (1.0 + 0.2 * i, 1.2)) for i in range(40)]
    back = [_pose(40.0 + i, (8.8 - 0.2 * i, 1.2)) for i in range(39)]
    door = {"t": 30.0, "kind": "decision", "landmark": "door_1", "category": "door", "position": [8.5, 0.0, 1.4],
            "snapshot": {}}
    read = {"t": 35.0, "kind": "attach", "landmark": "door_1", "label": "104", "confidence": 0.9}
    d = diagnose(_episode(tmp_path, there + back + [door, read] + _decisions(5)), PLAN, "104")
    assert "detection missed" not in d.causes


def test_untrue_directions_are_incorrect_human_info(tmp_path: Path) -> None:
    truth = {"t": 300.0, "kind": "sim_truth", "people": [{"t": 12.0, "npc": "N1", "kind": "where", "goal": "104",
                                                          "knew": True, "true": False, "responded": True}]}
    d = diagnose(_episode(tmp_path, _walk_west_end() + _decisions(5) + [truth]), PLAN, "104")
    assert d.causes[0] == "incorrect human info"


def test_misread_label_and_phantom_sign_are_incorrect_detection(tmp_path: Path) -> None:
    door = {"t": 10.0, "kind": "decision", "landmark": "door_0", "category": "door", "position": [3.0, 2.4, 1.4],
            "snapshot": {}}
    misread = {"t": 15.0, "kind": "attach", "landmark": "door_0", "label": "107", "confidence": 0.6}
    phantom = {"t": 20.0, "kind": "decision", "landmark": "sign_9", "category": "sign", "position": [1.0, 0.1, 1.6],
               "snapshot": {}}
    d = diagnose(_episode(tmp_path, _walk_west_end() + [door, misread, phantom]), PLAN, "104")
    assert d.causes[0] == "incorrect detection"
    assert any("not the door's number" in e for e in d.evidence)


def test_nearly_there_at_the_time_limit_is_a_timeout(tmp_path: Path) -> None:
    poses = [_pose(float(i), (1.0 + 0.1 * i, 1.2)) for i in range(60)]  # ends at x = 6.9, 1.8 m from the door
    d = diagnose(_episode(tmp_path, poses + _decisions(5)), PLAN, "104")
    assert d.causes[0] == "timeout"


def test_sign_naming_the_target_then_elsewhere_is_reasoning(tmp_path: Path) -> None:
    known = {"t": 10.0, "kind": "decision", "landmark": "frontier_a", "category": "frontier",
             "position": [1.5, 1.2, 0.0], "snapshot": {"0": {"name": "a sign", "text": ["right: 103-104"]}}}
    d = diagnose(_episode(tmp_path, _walk_west_end() + [known]), PLAN, "104")
    assert d.causes[0] == "reasoning failure" and "naming the target" in d.evidence[0]


def test_evaluation_keeps_the_old_entry_point(tmp_path: Path) -> None:
    log = _episode(tmp_path, _walk_west_end() + _decisions(5), grid=_blocked_at(6.0))
    assert classify_via_evaluation(log, "small", Task(id="x", world="small", goal="104"))[0] == "mapping failure"


def test_no_map_file_means_no_map_evidence_and_no_iou(tmp_path: Path) -> None:
    log = _episode(tmp_path, _walk_west_end() + _decisions(5))
    assert "mapping failure" not in diagnose(log, PLAN, "104").causes
    assert episode_metrics(log, PLAN).map_iou is None


def test_agreement_top1_and_top3() -> None:
    pred = {"a": ["reasoning failure", "timeout"], "b": ["timeout"], "c": ["mapping failure"]}
    labels = {"a": "timeout", "b": "timeout", "c": "reasoning failure", "zzz": "timeout"}
    ag = agreement(pred, labels)
    assert ag["n"] == 3 and ag["top1"] == pytest.approx(1 / 3) and ag["top3"] == pytest.approx(2 / 3)


def test_an_empty_memory_bank_is_the_look_around_case_not_a_leaf_failure() -> None:
    from py_trees.common import Status

    from reasonnav.behaviors.choose_landmark import ChooseLandmark
    from reasonnav.trees.harness import SimHarness
    from reasonnav.trees.runner import TreeRunner

    h = SimHarness("small", start=(6.0, 1.2, 0.0), goal="103")
    try:
        leaf = ChooseLandmark(name="Empty at t=0")
        h.robot.reset_map()
        r = TreeRunner(leaf, h.robot, log=h.log, **h.shared())
        r.tree.tick()
        assert leaf.status == Status.FAILURE  # the parent Selector then looks around
        assert h.log.of_kind("leaf_failure") == []
        (look,) = h.log.of_kind("look_around")
        assert look["leaf"] == "Empty at t=0" and "memory bank" in look["reason"]
    finally:
        h.close()
