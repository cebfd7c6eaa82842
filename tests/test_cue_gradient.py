"""Numbering-along-a-wall cue (vlm/cues/gradient.py): a predicted spot and a direction."""

from __future__ import annotations

import math

import numpy as np

from reasonnav.labels import parse_label
from reasonnav.perception.landmarks import DOOR, Landmark
from reasonnav.types import Pose2D
from reasonnav.vlm.belief import BeliefMap
from reasonnav.vlm.cues import CueContext
from reasonnav.vlm.cues.gradient import GradientCue, same_wall


def door(i, x, y, label, normal=-math.pi / 2):
    return Landmark(f"door_{i}", DOOR, (x, y, 0.0), normal=normal, visited=True, info={"label": label})


def ctx_for(lms, target, robot):
    return CueContext(target, parse_label(target), lms, robot, 3, 3, None,
                      lambda xy: math.hypot(xy[0] - robot.x, xy[1] - robot.y), [])


def test_two_doors_on_a_wall_predict_the_goal_spot_and_the_way():
    lms = [door(0, 0.0, 2.0, "3001"), door(1, 4.0, 2.0, "3003")]
    evs = GradientCue().observe(ctx_for(lms, "Room 3011", Pose2D(2.0, 1.0)))
    spot = [e for e in evs if e.kind == "spot"][0]
    assert math.dist(spot.spot, (20.0, 2.0)) < 1e-6  # 0.5 numbers per metre: 10 numbers on is 20 m
    heading = [e for e in evs if e.kind == "numbering"][0].heading
    assert abs(heading.yaw) < 1e-9  # East, the way the numbers rise
    b = BeliefMap((-10, -10, 40, 10))
    for e in evs:
        b.add(e)
    assert b.mass_near((20.0, 2.0), 5.0) > b.mass_near((-5.0, 2.0), 5.0) * 3


def test_descending_numbers_point_back_and_far_goals_give_only_a_direction():
    lms = [door(0, 0.0, 2.0, "3020"), door(1, 4.0, 2.0, "3018")]
    evs = GradientCue().observe(ctx_for(lms, "Room 3002", Pose2D(2.0, 1.0)))
    assert [e for e in evs if e.kind == "spot"][0].spot[0] > 30.0
    evs = GradientCue(max_extrapolation=10.0).observe(ctx_for(lms, "Room 3002", Pose2D(2.0, 1.0)))
    assert [e.kind for e in evs] == ["numbering"]


def test_doors_across_the_corridor_or_of_another_series_are_not_paired():
    a, b = door(0, 0.0, 2.0, "3001"), door(1, 3.0, -0.4, "3004", normal=math.pi / 2)
    assert not same_wall(a, b)
    assert GradientCue().observe(ctx_for([a, b], "Room 3011", Pose2D(1.0, 1.0))) == []
    lms = [door(0, 0.0, 2.0, "A101"), door(1, 4.0, 2.0, "A103")]
    assert GradientCue().observe(ctx_for(lms, "B111", Pose2D(2.0, 1.0))) == []


def _corridor_grid(end_x: float | None, seen_to: float, res: float = 0.1):
    """An East-West corridor y in [0, 2.4] (walls at y < 0 and y > 2.4), mapped free up to x = seen_to
    (unknown beyond), closed by a wall at x = end_x when given."""

    from reasonnav.types import OccupancyGrid

    data = np.full((int(6.0 / res), int(50.0 / res)), -1, np.int8)  # y from -1.5 to 4.5, x from -5 to 45
    origin = (-5.0, -1.5)

    def cells(x0, x1, y0, y1):
        c0, c1 = int((x0 - origin[0]) / res), int((x1 - origin[0]) / res)
        r0, r1 = int((y0 - origin[1]) / res), int((y1 - origin[1]) / res)
        return slice(max(r0, 0), r1), slice(max(c0, 0), c1)

    data[cells(-5.0, seen_to, 0.0, 2.4)] = 0
    data[cells(-5.0, seen_to, -0.3, 0.0)] = 100
    data[cells(-5.0, seen_to, 2.4, 2.7)] = 100
    if end_x is not None:
        data[cells(end_x, end_x + 0.3, -0.3, 2.7)] = 100
    return OccupancyGrid(data=data, resolution=res, origin=origin)


def test_a_spot_beyond_the_mapped_end_of_the_corridor_is_not_given():
    from reasonnav.vlm.cues.gradient import corridor_ends_before

    # Doors on the north wall (y = 2.4) facing South into the corridor: 3001 at x=0, 3003 at x=4,
    # 0.5 numbers per metre, so 3011 "should be" at x = 20; 3005 at x = 8.
    lms = [door(0, 0.0, 2.4, "3001"), door(1, 4.0, 2.4, "3003")]
    robot = Pose2D(6.0, 1.2)

    def spots(grid, target):
        ctx = CueContext(target, parse_label(target), lms, robot, 3, 3, grid,
                         lambda xy: math.hypot(xy[0] - robot.x, xy[1] - robot.y), [])
        return [e.spot for e in GradientCue().observe(ctx) if e.kind == "spot"]

    closed = _corridor_grid(end_x=12.0, seen_to=12.0)  # the corridor ends in a wall at x = 12
    assert corridor_ends_before(closed, lms[1], (20.0, 2.4))
    assert spots(closed, "Room 3011") == []  # the numbers cannot run on along this wall to x = 20
    assert len(spots(closed, "Room 3005")) == 1  # x = 8 lies before the end wall
    # Unknown beyond x = 10 (the map does not know yet): the spot stands.
    assert len(spots(_corridor_grid(end_x=None, seen_to=10.0), "Room 3011")) == 1
    # A long corridor mapped free past the spot: it stands.
    assert len(spots(_corridor_grid(end_x=None, seen_to=40.0), "Room 3011")) == 1
    # No map: it stands (nothing says otherwise).
    assert len(spots(None, "Room 3011")) == 1


def test_one_blocked_line_is_a_person_not_the_corridors_end():
    from reasonnav.vlm.cues.gradient import corridor_ends_before

    grid = _corridor_grid(end_x=None, seen_to=40.0)
    r, c = grid.world_to_cell(10.0, 1.4)  # a person-sized blob on the middle line, 1.4 m from the wall
    grid.data[r - 2:r + 3, c - 2:c + 3] = 100
    assert not corridor_ends_before(grid, door(1, 4.0, 2.4, "3003"), (20.0, 2.4))


def test_a_wall_one_cell_thick_ends_the_corridor_whatever_the_walk_s_phase():
    from reasonnav.vlm.cues.gradient import corridor_ends_before

    grid = _corridor_grid(end_x=None, seen_to=12.0, res=0.05)  # the robot's map is 5 cm
    r0, c = grid.world_to_cell(12.0, 0.0)
    grid.data[r0:r0 + 48, c] = 100  # a wall one cell (5 cm) thick across the corridor at x = 12
    for x0 in (3.93, 3.97, 4.0, 4.02, 4.05):  # door positions a little off: the walk's steps shift
        assert corridor_ends_before(grid, door(1, x0, 2.4, "3003"), (20.0, 2.4)), x0
