import math
import random

import numpy as np
import pytest

from reasonnav.perception.landmarks import (
    CARDINALS,
    DOOR,
    ELEVATOR,
    FRONTIER,
    PERSON,
    SIGN,
    Landmark,
    Snapshot,
    empty_directions,
)
from reasonnav.types import OccupancyGrid, Pose2D
from reasonnav.vlm.bench import random_bank
from reasonnav.vlm.reasoner import (
    ReasonerError,
    SymbolicReasoner,
    parse_note_legs,
    parse_room_number,
    text_mentions,
)


def lm(i, cat, x, y, visited=False, **info):
    return Landmark(f"{cat}_{i}", cat, (x, y, 0.0), visited=visited, info=info)


def test_parse_target_and_ranges():
    t = parse_room_number("Room 3027")
    assert (t.prefix, t.number, t.floor) == ("", 3027, 3)
    b = parse_room_number("B214")
    assert (b.prefix, b.number, b.floor) == ("B", 214, 2)
    assert text_mentions("Room 3026-3040", t)
    assert text_mentions("3001, 3027 Exam", t)
    assert not text_mentions("3001-3012", t)
    assert not text_mentions("B3001-B3040", t)
    assert text_mentions("B201-B220", b)


def test_sign_north_picks_northern_landmark():
    sign = lm(
        0,
        SIGN,
        0.0,
        0.0,
        visited=True,
        directions={**empty_directions(), "North": ["3026-3040"], "South": ["3001-3025"]},
    )
    lms = [sign, lm(1, DOOR, 0.5, -3.0), lm(2, FRONTIER, 0.0, 12.0), lm(3, DOOR, 6.0, 0.5)]
    snap = Snapshot(lms, robot=Pose2D(0.0, -1.0), floor=3)
    d = SymbolicReasoner().choose("Room 3027", snap)
    assert d.index == 2 and d.rule == "sign"
    assert "Sign 0 lists 3026-3040 to the North" in d.reasoning and d.reasoning.endswith("[2]")


def test_ascending_doors_east_skip_to_farthest():
    # Doors 3010, 3012 seen going East (2 m apart): 3030 lies ~20 m further East.
    lms = [
        lm(0, DOOR, 0.0, 0.0, visited=True, label="3010"),
        lm(1, DOOR, 2.0, 0.0, visited=True, label="3012"),
        lm(2, DOOR, 4.0, 0.0),
        lm(3, DOOR, 6.0, 0.0),
        lm(4, FRONTIER, 15.0, 0.0),
        lm(5, FRONTIER, -8.0, 0.0),
    ]
    d = SymbolicReasoner().choose("Room 3030", Snapshot(lms, robot=Pose2D(2.0, 0.5)))
    assert d.index == 4 and d.rule == "gradient"
    assert "3010" in d.reasoning and "3012" in d.reasoning


def test_descending_pattern_goes_back():
    lms = [
        lm(0, DOOR, 10.0, 0.0, visited=True, label="3020"),
        lm(1, DOOR, 12.0, 0.0, visited=True, label="3022"),
        lm(2, DOOR, 14.0, 0.0),
        lm(3, DOOR, 4.0, 0.0),
    ]
    d = SymbolicReasoner().choose("Room 3014", Snapshot(lms, robot=Pose2D(12.0, 0.5)))
    assert d.index == 3


def test_note_go_south_picks_southern_landmark():
    person = lm(0, PERSON, 0.0, 0.0, visited=True, note="Note: Go South, the room is on the East side.")
    lms = [person, lm(1, DOOR, 0.0, 4.0), lm(2, FRONTIER, 1.0, -9.0), lm(3, DOOR, 5.0, 0.0)]
    d = SymbolicReasoner().choose("Room 3027", Snapshot(lms, robot=Pose2D(0.0, 1.0)))
    assert d.index == 2 and d.rule == "note"


def test_note_with_distances_predicts_spot():
    person = lm(0, PERSON, 0.0, 0.0, visited=True, note="Note: Go West about 20 m, then North about 5 m.")
    lms = [person, lm(1, DOOR, -5.0, 0.0), lm(2, DOOR, -20.0, 5.0), lm(3, FRONTIER, -30.0, 0.0)]
    assert parse_note_legs(person.info["note"])[0].distance == 20.0
    d = SymbolicReasoner().choose("Room 3027", Snapshot(lms, robot=Pose2D(0.0, 0.0)))
    assert d.index == 2


def test_no_information_note_is_ignored_and_person_asked():
    lms = [
        lm(0, PERSON, 0.0, 0.0, visited=True, note="Note: no information gained."),
        lm(1, PERSON, 3.0, 0.0),
        lm(2, DOOR, 1.0, 1.0),
    ]
    d = SymbolicReasoner().choose("Room 3027", Snapshot(lms, robot=Pose2D(0.0, 0.0)))
    assert d.index == 1 and d.rule == "ask"


def test_far_person_not_asked_before_the_first_door_shows_the_numbering():
    lms = [lm(0, PERSON, 30.0, 0.0), lm(1, DOOR, 4.0, 0.0), lm(2, FRONTIER, 2.0, 2.0)]
    d = SymbolicReasoner().choose("Room 3027", Snapshot(lms, robot=Pose2D(0.0, 0.0)))
    assert d.index == 1 and d.rule == "explore", d.reasoning
    assert "shows the numbering" in d.reasoning


def read_door(i, x, y, label, normal):
    return Landmark(f"door_{i}", DOOR, (x, y, 0.0), normal=normal, visited=True, info={"label": label})


def test_a_person_seen_far_away_is_asked_before_crawling_doors_already_read_round():
    # Two doors read on a wall whose numbers make no pattern (too steep); the next door is a crawl.
    lms = [
        read_door(0, 0.0, 2.0, "3001", -math.pi / 2),
        read_door(1, 3.0, 2.0, "3040", -math.pi / 2),
        Landmark("door_2", DOOR, (6.0, 2.0, 0.0), normal=-math.pi / 2),
        lm(3, PERSON, 25.0, 0.0),
    ]
    d = SymbolicReasoner().choose("Room 3027", Snapshot(lms, robot=Pose2D(1.0, 0.0), floor=3))
    assert d.index == 3 and d.rule == "explore", d.reasoning
    # Without the person, a far unread sign is read before the crawl, and then a long way out.
    lms[3] = lm(3, SIGN, 25.0, 0.0)
    assert SymbolicReasoner().choose("Room 3027", Snapshot(lms, robot=Pose2D(1.0, 0.0), floor=3)).index == 3
    lms[3] = lm(3, FRONTIER, 15.0, 0.0)
    d = SymbolicReasoner().choose("Room 3027", Snapshot(lms, robot=Pose2D(1.0, 0.0), floor=3))
    assert d.index == 3, d.reasoning


def test_elevator_when_target_on_other_floor():
    lms = [lm(0, DOOR, 1.0, 0.0), lm(1, ELEVATOR, 10.0, 0.0)]
    d = SymbolicReasoner().choose("Room 4012", Snapshot(lms, robot=Pose2D(0.0, 0.0), floor=3))
    assert d.index == 1 and d.rule == "elevator"
    r = SymbolicReasoner()
    r.set_context(target_floor=3)
    assert r.choose("Room 4012", Snapshot(lms, robot=Pose2D(0.0, 0.0), floor=3)).index == 0


def test_path_distance_prefers_reachable_side():
    # A wall between the robot and a door 2 m away (around: 20 m); a door 4 m away in the open.
    data = np.zeros((100, 100), np.int8)
    data[50, 0:90] = 100  # wall along y = 5 m, gap at the east end
    grid = OccupancyGrid(data=data, resolution=0.1, origin=(0.0, 0.0))
    lms = [lm(0, DOOR, 1.0, 6.0), lm(1, DOOR, 1.0, 0.0)]
    snap = Snapshot(lms, robot=Pose2D(1.0, 4.0))
    assert SymbolicReasoner().choose("Room 3027", snap).index == 0  # Euclidean: the door 2 m away
    r = SymbolicReasoner()
    r.set_context(grid=grid)
    assert r.choose("Room 3027", snap).index == 1  # path: the door is ~17 m around the wall


def test_all_visited_raises():
    with pytest.raises(ReasonerError, match="no unvisited"):
        SymbolicReasoner().choose("Room 1", Snapshot([lm(0, DOOR, 0, 0, visited=True)], robot=Pose2D(0, 0)))


@pytest.mark.parametrize("seed", range(40))
def test_never_chooses_visited_property(seed):
    rng = random.Random(seed)
    snap, grid = random_bank(rng.randint(1, 40), seed=seed)
    if rng.random() < 0.3:
        snap.landmarks.append(lm(99, ELEVATOR, 5.0, 5.0, visited=rng.random() < 0.5))
    target = rng.choice(["Room 3027", "3005", "B214", "Dr. Lee", "Room 4001"])
    r = SymbolicReasoner()
    r.set_context(grid=grid if rng.random() < 0.5 else None)
    d = r.choose(target, snap)
    assert not snap.landmarks[d.index].visited
    assert d.reasoning.endswith(f"[{d.index}]")


def test_cardinal_parsing():
    legs = parse_note_legs("Note: Go North-East about 12 m, then West; the room is the second door on the South side.")
    assert [(x.cardinal, x.distance) for x in legs] == [("North-East", 12.0), ("West", None)]
    assert all(c in CARDINALS for c in [x.cardinal for x in legs])
    assert math.isclose(12.0, legs[0].distance)


def _door(i, x, y, number, normal, visited=True):
    d = lm(i, DOOR, x, y, visited=visited, label=number)
    d.normal = normal
    return d


def test_doors_facing_each_other_across_a_corridor_give_no_gradient():
    # 3007 on the west wall (facing East) and 3008 opposite (facing West): interleaved numbers, no
    # pattern along x. The reasoner must not extrapolate across the corridor.
    lms = [
        _door(0, 18.0, 10.0, "3007", 0.0),
        _door(1, 20.4, 10.0, "3008", math.pi),
        lm(2, FRONTIER, 19.2, 30.0),
        lm(3, FRONTIER, 80.0, 10.0),
    ]
    d = SymbolicReasoner().choose("Room 3037", Snapshot(lms, robot=Pose2D(19.2, 10.0), floor=3))
    assert d.rule != "gradient"


def test_same_wall_doors_still_give_a_gradient():
    lms = [
        _door(0, 10.0, 0.0, "3010", math.pi / 2),
        _door(1, 14.0, 0.0, "3012", math.pi / 2),
        lm(2, FRONTIER, 40.0, 1.0),
        lm(3, FRONTIER, -5.0, 1.0),
    ]
    d = SymbolicReasoner().choose("Room 3020", Snapshot(lms, robot=Pose2D(12.0, 1.0), floor=3))
    assert d.rule == "gradient" and d.index == 2


def test_reads_a_nearby_sign_before_following_a_vague_note():
    person = lm(0, PERSON, 0.0, 0.0, visited=True, note="Note: Go South; it is room 3037.")
    lms = [person, lm(1, SIGN, 4.0, 1.0), lm(2, FRONTIER, 0.0, -10.0), lm(3, DOOR, 3.0, -1.0)]
    d = SymbolicReasoner().choose("Room 3037", Snapshot(lms, robot=Pose2D(1.0, 0.0), floor=3))
    assert d.index == 1 and d.rule == "read_sign"


def test_a_note_with_distances_sharpens_a_sign_direction():
    # The sign says East for the target's range; the person said how far East and which way to turn.
    sign = lm(0, SIGN, 0.0, 0.0, visited=True, directions={**empty_directions(), "East": ["3025-3041"]})
    person = lm(1, PERSON, 1.0, 0.0, visited=True, note="Note: Go East about 50 m, then South about 15 m.")
    lms = [sign, person, lm(2, FRONTIER, 6.0, 3.0), lm(3, FRONTIER, 30.0, 0.0), lm(4, FRONTIER, 48.0, -5.0)]
    d = SymbolicReasoner().choose("Room 3027", Snapshot(lms, robot=Pose2D(2.0, 0.0), floor=3))
    assert d.index == 4 and d.rule == "note"


def _east_sign(span: str = "3025-3041"):
    return lm(0, SIGN, 0.0, 2.2, visited=True, directions={**empty_directions(), "East": [span]})


def test_following_a_sign_skips_doors_whose_numbers_are_out_of_range():
    # Door 3021 (read) is below 3025-3041: the robot skips ahead along the corridor instead of
    # reading the next door or entering the room beside it.
    lms = [
        _east_sign(),
        _door(1, 6.0, -0.2, "3021", math.pi / 2),
        lm(2, DOOR, 9.0, 2.6),
        lm(3, FRONTIER, 7.0, -2.0),
        lm(4, FRONTIER, 17.0, 1.2),
        lm(5, FRONTIER, 30.0, 1.2),
    ]
    d = SymbolicReasoner().choose("Room 3037", Snapshot(lms, robot=Pose2D(6.0, 1.2), floor=3))
    assert d.index == 4 and d.rule == "sign"
    assert "outside 3025-3041" in d.reasoning


def test_following_a_sign_reads_doors_inside_the_range():
    lms = [
        _east_sign(),
        _door(1, 6.0, -0.2, "3026", math.pi / 2),
        lm(2, DOOR, 9.0, 2.6),
        lm(3, FRONTIER, 17.0, 1.2),
    ]
    d = SymbolicReasoner().choose("Room 3037", Snapshot(lms, robot=Pose2D(6.0, 1.2), floor=3))
    assert d.index == 2 and "within 3025-3041" in d.reasoning


@pytest.mark.parametrize(("read", "skips"), [("1-110", True), ("1-160", True), ("1-163", False)])
def test_a_long_sign_range_is_read_door_by_door_only_near_the_goal(read, skips):
    # "1-109 to 1-170" in a 210-room building (development task d06): reading every door from 1-110
    # on took 600 s for 27 numbers; within the row's range the doors are skipped until 8 from the goal.
    lms = [
        _east_sign("1-109 to 1-170"),
        _door(1, 6.0, -0.2, read, math.pi / 2),
        lm(2, DOOR, 9.0, 2.6),
        lm(3, FRONTIER, 7.0, -2.0),
        lm(4, FRONTIER, 17.0, 1.2),
        lm(5, FRONTIER, 30.0, 1.2),
    ]
    d = SymbolicReasoner().choose("Room 1-170", Snapshot(lms, robot=Pose2D(6.0, 1.2), floor=1))
    if skips:
        assert d.index == 4 and "outside 162-170" in d.reasoning, d.reasoning
    else:
        assert d.index == 2 and "within 162-170" in d.reasoning, d.reasoning


def test_a_row_naming_the_room_itself_reads_the_doors_near_its_number():
    # "A-320 Reception" East; door A-317 read: within 4 of 320, so the doors are read one by one
    # (the row's span alone, 320-320, made every other door "outside" and the robot skip past it).
    lms = [
        _east_sign("A-320 Reception"),
        _door(1, 6.0, -0.2, "A-317", math.pi / 2),
        lm(2, DOOR, 9.0, 2.6),
        lm(3, FRONTIER, 17.0, 1.2),
    ]
    d = SymbolicReasoner().choose("Room A-320", Snapshot(lms, robot=Pose2D(6.0, 1.2), floor=3))
    assert d.index == 2 and "within 316-324" in d.reasoning, d.reasoning


def test_skipping_along_a_corridor_never_steps_into_a_room():
    # Corridor y in [0, 2.4], ending at x = 20 with a door in its end wall (facing West). The
    # frontier at x = 22 lies in the room behind that door: the step along the corridor is the
    # end door itself, which is read on arrival.
    end_door = lm(2, DOOR, 20.0, 1.2)
    end_door.normal = math.pi
    lms = [
        _east_sign("3025-3041"),
        _door(1, 10.0, -0.2, "3021", math.pi / 2),
        end_door,
        lm(3, FRONTIER, 22.0, 1.0),
    ]
    d = SymbolicReasoner().choose("Room 3037", Snapshot(lms, robot=Pose2D(12.0, 1.2), floor=3))
    assert d.index == 2 and "outside 3025-3041" in d.reasoning, d.reasoning


def test_following_a_sign_reads_a_door_when_none_read_nearby():
    lms = [_east_sign(), lm(1, DOOR, 5.0, 2.6), lm(2, FRONTIER, 11.0, 1.2), lm(3, FRONTIER, 2.0, 6.0)]
    d = SymbolicReasoner().choose("Room 3037", Snapshot(lms, robot=Pose2D(1.0, 1.2), floor=3))
    assert d.index == 1


def test_a_door_just_past_the_sign_across_the_corridor_is_on_the_signs_way():
    # The sign (north wall) points East; the door on the south wall 1.3 m past it lies 59 degrees
    # off the sign's direction, outside its cone, but along the corridor the sign points down
    # (multifloor-all b14: the goal's door, passed for 650 s; docs/benchmark.md, ninth pass).
    lms = [_east_sign("3025-3034"), lm(1, DOOR, 1.3, 0.0), lm(2, FRONTIER, 17.0, 1.2), lm(3, DOOR, 1.0, -4.0)]
    d = SymbolicReasoner().choose("Room 3025", Snapshot(lms, robot=Pose2D(0.5, 1.2), floor=3))
    assert d.index == 1 and d.rule == "sign"


def test_a_sign_further_along_is_read():
    lms = [_east_sign(), lm(1, SIGN, 8.0, 2.2), lm(2, FRONTIER, 11.0, 1.2), lm(3, SIGN, -6.0, 2.2)]
    d = SymbolicReasoner().choose("Room 3037", Snapshot(lms, robot=Pose2D(3.0, 1.2), floor=3))
    assert d.index == 1 and d.rule == "read_sign"


def test_a_sign_the_robot_has_just_passed_is_still_read():
    # Following a sign east, the robot has passed a sign 3 m back (at the junction it just
    # crossed): it is read. Measured: skipping such signs lost hospital h02 in the paper preset,
    # where the sign at the wing's mouth behind the robot said "3005-3016 North" (docs/benchmark.md,
    # "Issue 17, ninth pass").
    lms = [_east_sign(), lm(1, SIGN, 8.0, 2.2), lm(2, FRONTIER, 20.0, 1.2)]
    d = SymbolicReasoner().choose("Room 3037", Snapshot(lms, robot=Pose2D(11.0, 1.2), floor=3))
    assert d.index == 1 and d.rule == "read_sign"


def test_a_passed_sign_is_not_turned_back_for_when_the_numbers_put_the_goal_ahead():
    # Following a sign east, doors 3027 and 3029 on the south wall put 3037 near (26, -0.2), ahead
    # of the robot: a sign 5 m back is not worth the walk (multifloor m03 turned back 8 m for a
    # poster it had passed, with the goal's spot ahead; docs/benchmark.md, "Issue 17, tenth pass").
    lms = [
        _east_sign(),
        _door(1, 6.0, -0.2, "3027", math.pi / 2),
        _door(2, 10.0, -0.2, "3029", math.pi / 2),
        lm(3, SIGN, 8.0, 2.2),
        lm(4, FRONTIER, 21.0, 1.2),
    ]
    d = SymbolicReasoner().choose("Room 3037", Snapshot(lms, robot=Pose2D(13.0, 1.2), floor=3))
    assert d.index == 4 and d.rule == "gradient", d.reasoning
    # A sign beside the robot, or ahead of it, is still read on the way.
    lms[3] = lm(3, SIGN, 12.5, 2.2)
    d = SymbolicReasoner().choose("Room 3037", Snapshot(lms, robot=Pose2D(13.0, 1.2), floor=3))
    assert d.index == 3 and d.rule == "read_sign", d.reasoning
    # A spot the robot has checked with nothing near it is a failed prediction (step 5 drops it):
    # then it is no reason to pass a sign by. The robot stands 5 m from the spot, the only frontier
    # is 9 m past it, and the sign 4 m behind the robot is read.
    lms[3] = lm(3, SIGN, 17.0, 2.2)
    lms[4] = lm(4, FRONTIER, 35.0, 1.2)
    d = SymbolicReasoner().choose("Room 3037", Snapshot(lms, robot=Pose2D(21.0, 1.2), floor=3))
    assert d.index == 3 and d.rule == "read_sign", d.reasoning


def test_a_room_whose_door_was_read_is_no_way_on():
    # Door 3021 (read, not the goal) opens north off the corridor; the frontier behind it is inside
    # room 3021. The frontier south (an opening with no door seen) is taken instead, although it is
    # further (multifloor m02 walked round room 203 looking for 204; docs/benchmark.md, tenth pass).
    lms = [
        _door(0, 8.0, 2.4, "3021", -math.pi / 2),
        lm(1, FRONTIER, 7.5, 4.5),
        lm(2, FRONTIER, 7.0, -2.5),
        lm(3, FRONTIER, 25.0, 1.2),
    ]
    d = SymbolicReasoner().choose("Room 3037", Snapshot(lms, robot=Pose2D(8.0, 1.2), floor=3))
    assert d.index == 2, d.reasoning
    assert "1 frontier(s) inside rooms whose doors I have read are no way on" in d.reasoning
    # With nothing else left, the room is explored after all, and the reasoning says so.
    d = SymbolicReasoner().choose("Room 3037", Snapshot(lms[:2], robot=Pose2D(8.0, 1.2), floor=3))
    assert d.index == 1, d.reasoning
    assert "only frontiers inside rooms whose doors I have read are left" in d.reasoning
    # Behind a door not read yet, the room may be the goal: the door or the frontier behind it is
    # taken, not the opening across.
    unread = lm(0, DOOR, 8.0, 2.4)
    unread.normal = -math.pi / 2
    d = SymbolicReasoner().choose("Room 3037", Snapshot([unread] + lms[1:], robot=Pose2D(8.0, 1.2), floor=3))
    assert d.index in (0, 1), d.reasoning
    # A door with the goal's number (3037 for 3037A) may open onto the goal's suite: its room stays in.
    suite = [_door(0, 8.0, 2.4, "3037", -math.pi / 2)] + lms[1:]
    d = SymbolicReasoner().choose("Room 3037A", Snapshot(suite, robot=Pose2D(8.0, 1.2), floor=3))
    assert d.index == 1, d.reasoning


def test_a_vague_note_does_not_override_a_sign():
    person = lm(1, PERSON, 0.0, 8.0, visited=True, note="Note: Go South; it is room 3037.")
    lms = [
        _east_sign(),
        person,
        _door(2, 2.0, -0.2, "3021", math.pi / 2),
        lm(3, FRONTIER, 3.0, -3.0),
        lm(4, FRONTIER, 12.0, 1.2),
    ]
    d = SymbolicReasoner().choose("Room 3037", Snapshot(lms, robot=Pose2D(2.0, 1.2), floor=3))
    assert d.index == 4 and d.rule == "sign"


def test_a_vague_note_used_up_falls_back_to_asking():
    # "Go South" from the person, and the robot is already past everything South of them.
    person = lm(0, PERSON, 0.0, 10.0, visited=True, note="Note: Go South; it is room 3037.")
    lms = [person, lm(1, PERSON, 2.0, 0.0), lm(2, FRONTIER, 8.0, 14.0)]
    d = SymbolicReasoner().choose("Room 3037", Snapshot(lms, robot=Pose2D(0.0, 0.0), floor=3))
    assert d.index == 1 and d.rule == "ask"


def test_a_gradient_prediction_checked_on_the_ground_is_dropped():
    # 3019 and 3020 on one wall point East for 3022, but the robot stands at that spot and nothing
    # is left there: the prediction failed and the sign's direction is followed instead.
    lms = [
        lm(0, SIGN, 30.0, 2.2, visited=True, directions={**empty_directions(), "West": ["3017-3024"]}),
        _door(1, 12.0, 2.6, "3019", -math.pi / 2),
        _door(2, 18.0, 2.6, "3020", -math.pi / 2),
        lm(3, FRONTIER, 4.0, 1.2),
        lm(4, DOOR, 10.0, -0.2),
    ]
    snap = Snapshot(lms, robot=Pose2D(28.0, 1.2), floor=3)
    d = SymbolicReasoner().choose("Room 3022", snap)
    assert d.rule != "gradient"
    # Far from the spot, the same doors do predict it.
    snap2 = Snapshot(lms + [lm(5, FRONTIER, 29.0, 1.2)], robot=Pose2D(12.0, 1.2), floor=3)
    assert SymbolicReasoner().choose("Room 3022", snap2).rule == "gradient"


def test_the_latest_sign_of_a_chain_is_followed_wherever_the_robot_stands():
    # S1 says East for 3005-3016; S2, East of S1 at the wing's T, says North. In the wing the robot
    # may be nearer S1, but S1 pointed at S2, so S2's North is what holds.
    dirs1 = {**empty_directions(), "East": ["3005-3016 Consultation"]}
    dirs2 = {**empty_directions(), "North": ["3005-3016 Consultation"]}
    s1 = lm(0, SIGN, 12.4, 2.25, visited=True, directions=dirs1)
    s2 = lm(1, SIGN, 19.2, 0.15, visited=True, directions=dirs2)
    lms = [s1, s2, lm(2, FRONTIER, 19.0, 14.0), lm(3, FRONTIER, 26.0, 1.2), lm(4, DOOR, 17.8, 4.0)]
    d = SymbolicReasoner().choose("Room 3015", Snapshot(lms, robot=Pose2D(16.0, 3.0), floor=3))
    assert "Sign 1" in d.reasoning and d.index in (2, 4)


def test_door_numbers_give_a_direction_beyond_the_extrapolation_limit():
    # 3001 and 3003 on one wall, 6 m apart; 3041 would be 120 m on: too far to predict a spot, but
    # the numbers still say East. The robot heads East along the corridor, not into the West room.
    lms = [
        _door(0, 6.0, 2.4, "3003", -math.pi / 2),
        _door(1, 0.0, 2.4, "3001", -math.pi / 2),
        lm(2, FRONTIER, 1.0, -2.0),
        lm(3, FRONTIER, 15.0, 1.2),
        lm(4, FRONTIER, -4.0, 1.2),
    ]
    d = SymbolicReasoner().choose("Room 3041", Snapshot(lms, robot=Pose2D(4.0, 1.2), floor=3))
    assert d.rule == "numbering" and d.index == 3


def test_a_door_seen_again_beside_a_read_one_is_not_read_twice():
    lms = [
        _door(0, 10.0, 2.4, "3020", -math.pi / 2),
        lm(1, DOOR, 10.5, 3.1),  # the same door, seen again from inside the room
        lm(2, DOOR, 16.0, 2.4),
    ]
    d = SymbolicReasoner().choose("Room 3005", Snapshot(lms, robot=Pose2D(10.0, 1.2), floor=3))
    assert d.index == 2



def test_with_nothing_left_along_a_sign_the_belief_picks_in_its_direction():
    # A sign says North, but nothing lies along the corridor north of it: of the landmarks in the
    # sign's cone, the belief's value per metre picks, and the reasoning says so.
    sign = lm(0, SIGN, 0.0, 0.0, visited=True, directions={**empty_directions(), "North": ["3026-3040"]})
    lms = [sign, lm(1, FRONTIER, 6.0, 8.0), lm(2, FRONTIER, -9.0, 14.0), lm(3, DOOR, 0.0, -4.0)]
    d = SymbolicReasoner().choose("Room 3027", Snapshot(lms, robot=Pose2D(0.0, -1.0), floor=3))
    assert d.index in (1, 2) and d.rule == "sign", d.reasoning
    assert "in that direction from the sign" in d.reasoning and "sign (trust 0.9" in d.reasoning


def _poster(i, x, y):
    return lm(i, SIGN, x, y, visited=True, directions=empty_directions(), rows={})


def test_a_sign_read_with_no_text_shortens_the_detour_to_the_next_one():
    # Nothing known; an unread sign 7 m away. Fresh, it is read first (within sign_radius 10 m).
    base = [lm(1, SIGN, 7.0, 0.0), lm(2, FRONTIER, -6.0, 0.0), lm(3, DOOR, 1.0, 1.5)]
    robot = Pose2D(0.0, 0.0)
    d = SymbolicReasoner().choose("Room 3037", Snapshot(base, robot=robot, floor=3))
    assert d.rule == "read_sign" and d.index == 0
    # One "sign" read here had no text (a poster): only signs within 5 m are worth the detour.
    d = SymbolicReasoner().choose("Room 3037", Snapshot([_poster(0, -20.0, 0.0), *base], robot=robot, floor=3))
    assert d.rule != "read_sign" and d.index != 1
    near = [lm(1, SIGN, 4.0, 0.0), *base[1:]]
    d = SymbolicReasoner().choose("Room 3037", Snapshot([_poster(0, -20.0, 0.0), *near], robot=robot, floor=3))
    assert d.rule == "read_sign" and d.index == 1
    assert "1 of the 1 signs read here showed no text" in d.reasoning and "within 5.0 m" in d.reasoning
    # A sign read with text restores part of the trust (2/3: within 6.7 m).
    real = lm(4, SIGN, -20.0, 3.0, visited=True, directions={**empty_directions(), "West": ["3001-3010"]})
    d = SymbolicReasoner().choose("Room 3037", Snapshot([_poster(0, -20.0, 0.0), real, *base], robot=robot, floor=3))
    assert d.rule != "read_sign" and d.index != 2  # the 7 m sign is still beyond 6.7 m
    six = [lm(1, SIGN, 6.0, 0.0), *base[1:]]
    d = SymbolicReasoner().choose("Room 3037", Snapshot([_poster(0, -20.0, 0.0), real, *six], robot=robot, floor=3))
    assert d.rule == "read_sign" and d.index == 2


def test_turning_into_a_wing_the_doors_of_the_corridor_left_behind_do_not_say_skip():
    # A sign at the wing's mouth lists 3005-3016 North; the last door read is 3021, 7 m away in
    # the spine (across the sign's line). It says nothing about where the wing's numbering is, so
    # the wing's first door is read, not skipped past (h13, paper preset: 3005-3010 were skipped
    # on the way up the wing and the robot came back for 3009 from 3016 at its far end).
    sign = lm(0, SIGN, 0.0, 0.0, visited=True, directions={**empty_directions(), "North": ["3005-3016 Consultation"]})
    spine = lm(1, DOOR, 7.0, -1.2, visited=True, label="3021")
    wing = [lm(2, DOOR, -1.2, 4.0), lm(3, DOOR, 1.2, 6.0), lm(4, FRONTIER, 0.0, 11.0)]
    d = SymbolicReasoner().choose("Room 3009", Snapshot([sign, spine, *wing], robot=Pose2D(0.0, 1.0), floor=3))
    assert d.rule == "sign" and d.index == 2, d.reasoning
    assert "skip" not in d.reasoning
    # A door of the wing itself outside the range still says skip.
    inwing = lm(5, DOOR, 1.2, 2.0, visited=True, label="3021")
    d = SymbolicReasoner().choose("Room 3009", Snapshot([sign, inwing, *wing], robot=Pose2D(0.0, 1.0), floor=3))
    assert "skip the doors here" in d.reasoning


def test_a_second_skip_from_the_same_door_reads_once_the_numbers_say_the_range_is_here():
    # A sign lists 3040-3041 North (read as 3036-3044); door 3035 is read beside it. From there the
    # robot skips ahead. Having come 10 m past 3035 with no door read since (at 3 m a number that is
    # past 3036), it reads the doors here instead of skipping 12 m more (h09, paper preset: the
    # second skip from 3035 passed 3040 and 3041, and the robot came back for 3040).
    sign = lm(0, SIGN, 0.0, 0.0, visited=True, directions={**empty_directions(), "North": ["3040-3041 Stairs"]})
    last = lm(1, DOOR, 1.2, 4.5, visited=True, label="3035")
    ahead = [lm(2, DOOR, -1.2, 16.0), lm(3, FRONTIER, 0.0, 17.0), lm(4, FRONTIER, 0.0, 26.0)]
    near = SymbolicReasoner().choose("Room 3040", Snapshot([sign, last, *ahead], robot=Pose2D(0.0, 5.0), floor=3))
    assert near.rule == "sign" and near.index == 3, near.reasoning
    assert "skip the doors here" in near.reasoning
    on = SymbolicReasoner().choose("Room 3040", Snapshot([sign, last, *ahead], robot=Pose2D(0.0, 14.5), floor=3))
    assert on.rule == "sign" and on.index == 2, on.reasoning
    assert "1 number(s) short of 3036-3044 and I have come 10 m past it" in on.reasoning
    # Were rooms 12 m a number, 10 m past 3035 would not reach 3036: the robot skips on.
    far = SymbolicReasoner(metres_per_number=12.0).choose(
        "Room 3040", Snapshot([sign, last, *ahead], robot=Pose2D(0.0, 14.5), floor=3)
    )
    assert far.index == 4 and "skip the doors here" in far.reasoning, far.reasoning


def test_a_door_number_spot_is_looked_for_from_the_corridor_not_from_the_room_behind_its_wall():
    # Doors 104 and 114 on the north wall of an east-west corridor (faces south) put 116 at
    # (36.8, 2.4). The frontier nearest that spot is inside the room behind the wall (35, 3.7); the
    # one in the corridor (38.5, 0.5) is chosen (g-small-1: the robot searched room 116 itself and
    # stood 0.9 m from its door, too close to see it).
    south = -math.pi / 2
    lms = [
        Landmark("door_0", DOOR, (8.0, 2.4, 0.0), visited=True, info={"label": "104"}, normal=south),
        Landmark("door_1", DOOR, (32.0, 2.4, 0.0), visited=True, info={"label": "114"}, normal=south),
        lm(2, FRONTIER, 35.0, 3.7),
        lm(3, FRONTIER, 38.5, 0.5),
        lm(4, FRONTIER, 2.0, 1.0),
    ]
    d = SymbolicReasoner().choose("Room 116", Snapshot(lms, robot=Pose2D(33.0, 1.2)))
    assert d.rule == "gradient" and d.index == 3, d.reasoning


def test_a_persons_direction_does_not_count_numbers_passed_on_the_way():
    # A person said "go West, then North": the numbers along the West leg need not run towards the
    # goal's, so 10 m past door 3018 the robot keeps skipping (h02, paper preset: it read 3021).
    person = lm(0, PERSON, 40.0, 1.2, visited=True, note="Note: Go West, then North; the room is on the East side.")
    last = lm(1, DOOR, 36.0, 2.4, visited=True, label="3018")
    ahead = [lm(2, DOOR, 25.0, 2.4), lm(3, FRONTIER, 14.5, 1.2)]
    d = SymbolicReasoner().choose("Room 3012", Snapshot([person, last, *ahead], robot=Pose2D(26.0, 1.2), floor=3))
    assert d.index == 3 and "skip the doors here" in d.reasoning, d.reasoning


def _west_end(*extra):
    # A110 and A111 read on the south wall (facing North), one unread door across on the north wall.
    return [
        _door(0, 5.4, 0.0, "A110", math.pi / 2),
        _door(1, 1.8, 0.0, "A111", math.pi / 2),
        _door(2, 2.1, 2.4, None, -math.pi / 2, visited=False),
        lm(3, FRONTIER, 15.0, 1.2),
        *extra,
    ]


def test_before_following_one_walls_numbers_the_door_across_is_read():
    # The south wall's numbers fall going East, towards A101; but a U-shaped run comes back along the
    # north wall, so A101 may be the door across. It is 1.5 m away: read it before going East.
    d = SymbolicReasoner().choose("Room A101", Snapshot(_west_end(), robot=Pose2D(1.2, 1.2), floor=1))
    assert d.index == 2 and d.rule == "across"
    assert "across" in d.reasoning


def test_the_door_across_is_not_read_once_its_wall_is_read_nearby():
    lms = _west_end(_door(4, 6.0, 2.4, "A102", -math.pi / 2))
    d = SymbolicReasoner().choose("Room A101", Snapshot(lms, robot=Pose2D(1.2, 1.2), floor=1))
    assert d.rule != "across" and d.index != 2


def test_a_far_door_across_is_not_turned_back_for():
    lms = _west_end()
    d = SymbolicReasoner().choose("Room A101", Snapshot(lms, robot=Pose2D(9.0, 1.2), floor=1))
    assert d.rule != "across"
    d = SymbolicReasoner(across_reach=10.0).choose("Room A101", Snapshot(lms, robot=Pose2D(9.0, 1.2), floor=1))
    assert d.rule == "across" and d.index == 2


def test_the_door_across_gives_way_to_a_signs_direction():
    sign = lm(4, SIGN, 3.0, 2.3, visited=True, directions={**empty_directions(), "East": ["A101-A105"]})
    d = SymbolicReasoner().choose("Room A101", Snapshot(_west_end(sign), robot=Pose2D(1.2, 1.2), floor=1))
    assert d.rule != "across" and d.index == 3


def test_odd_and_even_sides_need_no_door_read_across():
    # 3002 and 3004 on the south wall: the odd numbers are across, interleaved; nothing to learn there.
    lms = [
        _door(0, 5.4, 0.0, "3004", math.pi / 2),
        _door(1, 1.8, 0.0, "3002", math.pi / 2),
        _door(2, 2.1, 2.4, None, -math.pi / 2, visited=False),
        lm(3, FRONTIER, 15.0, 1.2),
    ]
    d = SymbolicReasoner().choose("Room 3017", Snapshot(lms, robot=Pose2D(1.2, 1.2), floor=3))
    assert d.rule != "across" and d.index == 3
