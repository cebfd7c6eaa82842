"""Already-looked-here cue (vlm/cues/visited.py): read doors and mapped space lower the belief."""

from __future__ import annotations

import math

import numpy as np

from reasonnav.labels import parse_label
from reasonnav.perception.landmarks import DOOR, Landmark
from reasonnav.types import OccupancyGrid, Pose2D
from reasonnav.vlm.belief import BeliefMap
from reasonnav.vlm.cues import CueContext
from reasonnav.vlm.cues.visited import VisitedCue, checked, seen_again


def door(i, x, y, label=None):
    info = {"label": label} if label else {}
    return Landmark(f"door_{i}", DOOR, (x, y, 0.0), visited=label is not None, info=info)


def test_a_prediction_on_a_wall_line_counts_as_checked_once_the_corridor_in_front_is_seen():
    # The map: a corridor y in [0, 2.4) seen free for x < 40, walls unknown behind their faces.
    data = np.full((80, 1000), -1, np.int8)  # 50 m x 4 m, origin (0, -0.8)
    data[16:64, :800] = 0
    grid = OccupancyGrid(data=data, resolution=0.05, origin=(0.0, -0.8))
    assert checked((30.0, 2.6), Pose2D(5.0, 1.2), grid, 6.0)  # in front: seen
    assert not checked((45.0, 2.6), Pose2D(5.0, 1.2), grid, 6.0)  # beyond the seen part
    assert checked((45.0, 2.6), Pose2D(44.0, 1.2), None, 6.0)  # the robot is there


def test_read_doors_and_mapped_free_space_lower_the_belief():
    data = np.full((80, 1000), -1, np.int8)
    data[16:64, :400] = 0  # seen free for x < 20
    grid = OccupancyGrid(data=data, resolution=0.05, origin=(0.0, -0.8))
    lms = [door(0, 30.0, 2.5, "3001"), door(1, 40.0, 2.5)]
    robot = Pose2D(5.0, 1.0)
    ctx = CueContext("3027", parse_label("3027"), lms, robot, 3, 3, grid,
                     lambda xy: math.hypot(xy[0] - robot.x, xy[1] - robot.y), [1])
    (ev,) = VisitedCue().observe(ctx)
    b = BeliefMap((0, -5, 50, 5))
    b.add(ev)
    assert b.value_at((10.0, 1.0)) < b.value_at((45.0, 1.0))  # mapped free vs unknown
    assert b.value_at((30.0, 2.5)) < b.value_at((36.0, 2.5))  # the read door is not the goal


def test_a_door_seen_again_beside_a_read_one_is_named():
    lms = [door(0, 0.0, 2.0, "3001"), door(1, 0.6, 2.0), door(2, 5.0, 2.0)]
    assert seen_again(lms, [1, 2], 1.2) == [1]
