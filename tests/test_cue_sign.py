"""Sign-direction cue (vlm/cues/sign.py): the row listing the goal gives a heading and a cone."""

from __future__ import annotations

import math

from reasonnav.labels import parse_label
from reasonnav.perception.landmarks import DOOR, SIGN, Landmark, empty_directions
from reasonnav.types import Pose2D
from reasonnav.vlm.belief import BeliefMap
from reasonnav.vlm.cues import CueContext
from reasonnav.vlm.cues.sign import SignCue, sign_direction


def ctx_for(lms, target="Room 3027", robot=Pose2D(0.0, -1.0)):
    return CueContext(target, parse_label(target), lms, robot, 3, 3, None,
                      lambda xy: math.hypot(xy[0] - robot.x, xy[1] - robot.y),
                      [i for i, lm in enumerate(lms) if not lm.visited])


def sign(i, x, y, **rows):
    return Landmark(f"sign_{i}", SIGN, (x, y, 1.5), visited=True, info={"directions": {**empty_directions(), **rows}})


def test_the_row_listing_the_goal_gives_a_heading_and_moves_the_belief_that_way():
    lms = [sign(0, 0.0, 0.0, North=["3026-3040"], South=["3001-3025"]), Landmark("sign_u", SIGN, (5.0, 5.0, 1.5))]
    evs = SignCue().observe(ctx_for(lms))
    (ev,) = [e for e in evs if e.kind == "sign"]
    assert ev.landmark == 0 and ev.heading.span == (3026, 3040)
    assert abs(ev.heading.yaw - math.pi / 2) < 1e-9 and ev.trust == 0.9
    assert "Sign 0 lists 3026-3040 to the North" == ev.text
    (unread,) = [e for e in evs if e.kind == "unread_sign"]
    assert unread.informative == {1: 0.9}
    b = BeliefMap((-20, -20, 20, 20))
    assert b.add(ev) > 0.1
    assert b.mass_near((0.0, 15.0), 5.0) > 3 * b.mass_near((0.0, -15.0), 5.0)


def test_no_row_for_the_goal_gives_no_heading():
    lms = [sign(0, 0.0, 0.0, North=["3001-3012"]), Landmark("door_1", DOOR, (1.0, 1.0, 0.0))]
    assert [e.kind for e in SignCue().observe(ctx_for(lms))] == []


def test_a_sign_reached_by_following_another_supersedes_it():
    lms = [sign(0, 0.0, 0.0, North=["3020-3040"]), sign(1, 0.0, 20.0, East=["3026-3030"])]
    # Standing nearer the first sign, the robot still follows the second (it got there by the first).
    assert sign_direction(parse_label("3027"), lms, Pose2D(0.0, 8.0))[:2] == (1, "East")


def test_a_row_naming_the_room_outranks_a_range_holding_it():
    # OCR read the North row "1086-1100" as "1085-1100": the East row names 1085 itself.
    lms = [sign(0, 0.0, 0.0, North=["1085-1100 Support"], East=["1085 Stairs"], West=["1001-1050"])]
    assert sign_direction(parse_label("1085"), lms, Pose2D(0.0, -1.0)) == (0, "East", "1085 Stairs")
    # Of two ranges holding the goal, the narrower one wins, whatever the cardinal order.
    lms = [sign(0, 0.0, 0.0, North=["1001-1100"], South=["1080-1090"])]
    assert sign_direction(parse_label("1085"), lms, Pose2D(0.0, -1.0))[:2] == (0, "South")
    # One row: it is followed, as before.
    lms = [sign(0, 0.0, 0.0, North=["1001-1100"])]
    assert sign_direction(parse_label("1085"), lms, Pose2D(0.0, -1.0))[:2] == (0, "North")


def test_signs_read_with_no_text_lower_the_worth_of_unread_ones():
    from reasonnav.vlm.cues.sign import sign_record, sign_reliability

    poster = sign(0, 0.0, 0.0)  # read: every row empty (a poster taken for a sign)
    real = sign(1, 10.0, 0.0, North=["3026-3040"])
    failed = Landmark("sign_2", SIGN, (5.0, 0.0, 1.5), visited=True)  # never read (unreachable)
    unread = Landmark("sign_u", SIGN, (5.0, 5.0, 1.5))
    assert sign_record([unread, failed]) == (0, 0) and sign_reliability([unread]) == 1.0
    assert sign_record([poster, failed, unread]) == (0, 1) and sign_reliability([poster]) == 0.5
    assert sign_reliability([poster, sign(3, 0.0, 3.0)]) == 1 / 3
    assert sign_reliability([poster, real]) == 2 / 3
    (ev,) = [e for e in SignCue().observe(ctx_for([poster, unread])) if e.kind == "unread_sign"]
    assert ev.informative == {1: 0.9 * 0.5} and ev.data["p"] == 0.5
