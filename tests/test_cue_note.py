"""Person's-note cue (vlm/cues/note.py): a spot from distances, a direction from a vague note."""

from __future__ import annotations

import math

from reasonnav.labels import parse_label
from reasonnav.perception.landmarks import PERSON, Landmark
from reasonnav.types import Pose2D
from reasonnav.vlm.cues import CueContext
from reasonnav.vlm.cues.note import NoteCue, note_spot, parse_note_legs


def person(i, x, y, note=None, t=0.0):
    info = {"note": note} if note is not None else {}
    return Landmark(f"person_{i}", PERSON, (x, y, 0.9), visited=note is not None, info=info, last_seen=t)


def ctx_for(lms):
    robot = Pose2D(0.0, 0.0)
    return CueContext("Room 3027", parse_label("3027"), lms, robot, 3, 3, None,
                      lambda xy: math.hypot(xy[0] - robot.x, xy[1] - robot.y),
                      [i for i, lm in enumerate(lms) if not lm.visited])


def test_a_note_with_distances_puts_the_goal_at_a_spot():
    lms = [person(0, 0.0, 0.0, "Go East about 20 m, then North 5 m"), person(1, 30.0, 0.0)]
    evs = NoteCue().observe(ctx_for(lms))
    note = [e for e in evs if e.kind == "note"][0]
    assert math.dist(note.spot, (20.0, 5.0)) < 1e-6 and note.landmark == 0
    assert note.trust < 0.9  # below a sign's: a note can be a lie
    assert [e for e in evs if e.kind == "unasked_person"][0].informative == {1: note.trust}


def test_a_vague_note_gives_a_direction_and_the_latest_note_wins():
    lms = [person(0, 0.0, 0.0, "Go West", t=1.0), person(1, 2.0, 0.0, "Go South", t=5.0)]
    note = [e for e in NoteCue().observe(ctx_for(lms)) if e.kind == "note"][0]
    assert note.spot is None and note.landmark == 1 and abs(math.sin(note.heading.yaw) + 1.0) < 1e-9


def test_no_information_notes_say_nothing():
    lms = [person(0, 0.0, 0.0, "I don't know, sorry")]
    assert NoteCue().observe(ctx_for(lms)) == []
    assert math.dist(note_spot((0.0, 0.0), parse_note_legs("Go North")), (0.0, 5.0)) < 1e-9
