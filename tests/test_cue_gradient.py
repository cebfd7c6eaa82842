"""Numbering-along-a-wall cue (vlm/cues/gradient.py): a predicted spot and a direction."""

from __future__ import annotations

import math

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
