"""Directory cue (vlm/cues/directory.py): a name goal makes the directory the informative step."""

from __future__ import annotations

import math

from reasonnav.labels import parse_label
from reasonnav.perception.landmarks import DOOR, Landmark, Snapshot
from reasonnav.types import Pose2D
from reasonnav.vlm.cues import CueContext
from reasonnav.vlm.cues.directory import DIRECTORY, DirectoryCue
from reasonnav.vlm.reasoner import SymbolicReasoner


def test_a_name_goal_makes_the_directory_informative_and_it_is_chosen():
    lms = [Landmark("door_1", DOOR, (1.0, 0.0, 0.0)), Landmark("directory", DIRECTORY, (0.0, 0.0, 0.0))]
    robot = Pose2D(0.0, 0.0)
    ctx = CueContext("Dr. Lee", parse_label("Dr. Lee"), lms, robot, 1, None, None,
                     lambda xy: math.hypot(*xy), [0, 1])
    (ev,) = DirectoryCue().observe(ctx)
    assert ev.informative == {1: 1.0}
    d = SymbolicReasoner().choose("Dr. Lee", Snapshot(lms, robot=robot, floor=1))
    assert d.index == 1 and d.rule == "directory" and "directory" in d.cues


def test_a_room_goal_gives_no_directory_evidence():
    lms = [Landmark("directory", DIRECTORY, (0.0, 0.0, 0.0))]
    ctx = CueContext("3027", parse_label("3027"), lms, Pose2D(0, 0), 3, 3, None, lambda xy: 0.0, [0])
    assert DirectoryCue().observe(ctx) == []
