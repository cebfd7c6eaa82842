"""Cue models of the offline reasoner: prefix / wing (series) and floor (find the elevator)."""

from __future__ import annotations

import math

from reasonnav.labels import parse_label
from reasonnav.perception.landmarks import DOOR, ELEVATOR, FRONTIER, PERSON, SIGN, Landmark, Snapshot, empty_directions
from reasonnav.types import Pose2D
from reasonnav.vlm.cues.floor import elevator_sign
from reasonnav.vlm.cues.series import series_evidence
from reasonnav.vlm.reasoner import SymbolicReasoner


def door(i: int, x: float, y: float, label: str | None = None, normal: float = -math.pi / 2) -> Landmark:
    info = {"label": label} if label is not None else {}
    return Landmark(f"door_{i}", DOOR, (x, y, 0.0), normal=normal, visited=label is not None, info=info)


def wing_a_corridor() -> list[Landmark]:
    """A corridor along x whose read doors are all wing A's; unread doors beside them; a far frontier."""
    return [
        door(0, 2.0, 2.4, "A101"),
        door(1, 5.0, 2.4, "A102"),
        door(2, 8.0, 2.4),
        door(3, 11.0, 2.4),
        Landmark("frontier_f", FRONTIER, (-6.0, 1.2, 0.0)),
        door(5, 4.0, 0.0, normal=math.pi / 2),  # the opposite wall: the same corridor
    ]


def test_series_rules_out_doors_among_another_wing():
    lms = wing_a_corridor()
    ev = series_evidence(parse_label("B214"), lms)
    assert ev.ruled_out == {2, 3, 5}
    assert ev.other_series == ["A101", "A102"]
    # The goal's own series, or a goal in no series at all read here: no evidence.
    assert series_evidence(parse_label("A110"), lms).ruled_out == set()
    assert series_evidence(None, lms).ruled_out == set()


def test_series_keeps_doors_round_a_corner_and_near_the_goals_series():
    lms = wing_a_corridor() + [door(6, 12.0, 5.0, normal=0.0), door(7, 10.0, 4.0, "B201", normal=0.0)]
    ev = series_evidence(parse_label("B214"), lms)
    # Door 6 faces another corridor; doors 2 and 3 are nearer the read B door than any A door:
    # only the door across from A101 / A102 stays ruled out.
    assert ev.ruled_out == {5}


def test_reasoner_leaves_the_wing_instead_of_reading_its_doors():
    lms = wing_a_corridor()
    d = SymbolicReasoner().choose("Room B214", Snapshot(lms, robot=Pose2D(6.0, 1.2), floor=2))
    assert lms[d.index].category == FRONTIER, d.reasoning
    assert "another series" in d.reasoning
    # The same corridor with a goal of its own series: the unread door nearby is read.
    d = SymbolicReasoner().choose("Room A103", Snapshot(lms, robot=Pose2D(6.0, 1.2), floor=1))
    assert lms[d.index].category == DOOR


def test_blocks_format_is_a_series_too():
    lms = [door(0, 2.0, 2.4, "1-101"), door(1, 5.0, 2.4, "1-102"), door(2, 8.0, 2.4)]
    assert series_evidence(parse_label("2-115"), lms).ruled_out == {2}


def elevator_sign_lm(i: int, x: float, cardinal: str, visited: bool = True) -> Landmark:
    directions = empty_directions()
    directions[cardinal] = ["Elevator", "101-110"]
    return Landmark(f"sign_{i}", SIGN, (x, 0.0, 1.6), visited=visited, info={"directions": directions})


def test_elevator_sign_cue():
    lms = [elevator_sign_lm(0, 0.0, "West"), elevator_sign_lm(1, 5.0, "East", visited=False)]
    assert elevator_sign(lms) == (0, "West")
    directions = empty_directions()
    directions["North"] = ["Elevation 3027"]  # not a word for an elevator
    assert elevator_sign([Landmark("s", SIGN, (0.0, 0.0, 1.6), visited=True, info={"directions": directions})]) is None


def test_goal_on_another_floor_follows_the_elevator_row_not_the_doors():
    lms = [
        elevator_sign_lm(0, 0.0, "West"),
        door(1, 2.0, 2.4),  # this floor's doors cannot be the goal
        Landmark("frontier_w", FRONTIER, (-9.0, 1.2, 0.0)),
        Landmark("frontier_e", FRONTIER, (9.0, 1.2, 0.0)),
    ]
    d = SymbolicReasoner().choose("Room 3027", Snapshot(lms, robot=Pose2D(1.0, 1.2), floor=1))
    assert (lms[d.index].id, d.rule) == ("frontier_w", "elevator_sign"), d.reasoning


def test_goal_on_another_floor_explores_instead_of_reading_doors():
    lms = [door(1, 2.0, 2.4), Landmark("frontier_e", FRONTIER, (12.0, 1.2, 0.0))]
    d = SymbolicReasoner().choose("Room B-219", Snapshot(lms, robot=Pose2D(1.0, 1.2), floor=1))
    assert (lms[d.index].id, d.rule) == ("frontier_e", "find_elevator"), d.reasoning
    # Once an elevator is in view it is taken.
    lms.append(Landmark("elevator_0", ELEVATOR, (20.0, 0.0, 1.0)))
    d = SymbolicReasoner().choose("Room B-219", Snapshot(lms, robot=Pose2D(1.0, 1.2), floor=1))
    assert d.rule == "elevator"


def test_elevator_search_prefers_a_far_sign_or_person_to_the_nearest_frontier():
    # Floor 1, goal on floor 3, nothing read: a sign seen 25 m down the corridor tells more per
    # metre than the frontier 3 m away (the old rule took the nearest frontier, crawling round the start).
    lms = [
        door(0, 2.0, 2.4),
        Landmark("frontier_near", FRONTIER, (3.0, -1.5, 0.0)),
        Landmark("frontier_far", FRONTIER, (30.0, 1.2, 0.0)),
        Landmark("sign_far", SIGN, (25.0, 2.4, 1.6)),
    ]
    d = SymbolicReasoner().choose("Room B-319", Snapshot(lms, robot=Pose2D(1.0, 1.2), floor=1))
    assert (lms[d.index].id, d.rule) == ("sign_far", "find_elevator"), d.reasoning
    # A person in view is asked too, however far.
    lms[3] = Landmark("person_far", PERSON, (20.0, 1.2, 0.9))
    d = SymbolicReasoner().choose("Room B-319", Snapshot(lms, robot=Pose2D(1.0, 1.2), floor=1))
    assert lms[d.index].id == "person_far", d.reasoning


def test_elevator_search_leaves_frontiers_inside_rooms():
    # Corridor y in [0, 2.4]; door 0 on the north wall faces south into it. The frontier behind it
    # (in the room) is nearer than the corridor's far frontier but is a dead end.
    lms = [
        door(0, 4.0, 2.4),
        Landmark("frontier_room", FRONTIER, (4.5, 4.0, 0.0)),
        Landmark("frontier_corridor", FRONTIER, (22.0, 1.2, 0.0)),
    ]
    d = SymbolicReasoner().choose("Room B-319", Snapshot(lms, robot=Pose2D(1.0, 1.2), floor=1))
    assert lms[d.index].id == "frontier_corridor", d.reasoning
    # With only the room's frontier left, it is explored.
    d = SymbolicReasoner().choose("Room B-319", Snapshot(lms[:2], robot=Pose2D(1.0, 1.2), floor=1))
    assert lms[d.index].id == "frontier_room", d.reasoning


def test_following_an_elevator_row_reads_the_signs_it_passes_and_never_steps_back():
    lms = [
        elevator_sign_lm(0, 0.0, "East"),
        Landmark("sign_1", SIGN, (8.0, 2.4, 1.6)),  # unread, ahead along the row
        door(2, 10.0, 2.4),
        Landmark("frontier_e", FRONTIER, (16.0, 1.2, 0.0)),
    ]
    d = SymbolicReasoner().choose("Room 3027", Snapshot(lms, robot=Pose2D(4.0, 1.2), floor=1))
    assert (lms[d.index].id, d.rule) == ("sign_1", "read_sign"), d.reasoning
    # At the corridor's end, with only doors just behind: no step back door by door.
    lms = [
        elevator_sign_lm(0, 0.0, "East"),
        door(1, 17.0, 2.4),
        door(2, 14.0, 2.4),
        Landmark("frontier_w", FRONTIER, (-12.0, 1.2, 0.0)),
    ]
    d = SymbolicReasoner().choose("Room 3027", Snapshot(lms, robot=Pose2D(18.0, 1.2), floor=1))
    assert lms[d.index].category != DOOR and d.rule == "find_elevator", d.reasoning


def test_the_elevator_row_of_the_sign_reached_by_following_another_is_followed():
    # Sign 0 points East to the elevator; sign 1, reached that way, points North. Standing nearer
    # sign 0 again (or having seen it last), the robot follows sign 1.
    lms = [elevator_sign_lm(0, 0.0, "East"), elevator_sign_lm(1, 20.0, "North")]
    lms[0].last_seen = 50.0
    assert elevator_sign(lms, Pose2D(8.0, 0.0)) == (1, "North")


def test_department_cue_links_a_department_sign_to_the_goal():
    from reasonnav.vlm.cues.department import goal_department, names_department

    directory = Landmark("directory_0", "directory", (0.0, 0.0, 0.0), visited=True,
                         info={"note": "Dr. Kim is in room 214, department Radiology."})
    assert goal_department(parse_label("Room 214"), [directory]) == "Radiology"
    assert goal_department(parse_label("Room 215"), [directory]) is None
    assert names_department("Radiology", "radiology") and not names_department("Radiology West", "West Wing")
    directions = empty_directions()
    directions["West"] = ["Radiology"]
    directions["East"] = ["Cardiology", "Elevator"]
    lms = [
        directory,
        Landmark("sign_0", SIGN, (0.0, 0.0, 1.6), visited=True, info={"directions": directions}),
        Landmark("frontier_w", FRONTIER, (-9.0, 1.2, 0.0)),
        Landmark("frontier_e", FRONTIER, (9.0, 1.2, 0.0)),
    ]
    d = SymbolicReasoner().choose("Room 214", Snapshot(lms, robot=Pose2D(1.0, 1.2), floor=2))
    assert lms[d.index].id == "frontier_w" and "Radiology" in d.reasoning, d.reasoning
    # Without the directory's note the department sign says nothing about the goal.
    d = SymbolicReasoner().choose("Room 214", Snapshot(lms[1:], robot=Pose2D(1.0, 1.2), floor=2))
    assert "Radiology" not in d.reasoning


def test_floor_series_and_department_cues_as_evidence():
    import math as _m

    from reasonnav.vlm.cues import CueContext
    from reasonnav.vlm.cues.floor import FloorCue
    from reasonnav.vlm.cues.series import SeriesCue

    lms = wing_a_corridor() + [elevator_sign_lm(9, 0.0, "West")]
    robot = Pose2D(6.0, 1.2)
    cands = [i for i, lm in enumerate(lms) if not lm.visited]
    ctx = CueContext("B214", parse_label("B214"), lms, robot, 1, 2, None,
                     lambda xy: _m.hypot(xy[0] - robot.x, xy[1] - robot.y), cands)
    (wing,) = SeriesCue().observe(ctx)
    assert wing.ruled_out == {2, 3, 5} and wing.field is not None and "another series" in wing.text
    floor_ev, sign_ev = FloorCue().observe(ctx)
    assert floor_ev.kind == "floor" and floor_ev.ruled_out == {2, 3, 5} and floor_ev.data["elevators"] == []
    assert sign_ev.kind == "elevator_sign" and sign_ev.landmark == 6
    # Same floor: the floor cue says nothing.
    ctx.target_floor = 1
    assert FloorCue().observe(ctx) == []


def test_the_reasoning_lists_the_cues_that_moved_the_decision():
    lms = wing_a_corridor()
    d = SymbolicReasoner().choose("Room B214", Snapshot(lms, robot=Pose2D(6.0, 1.2), floor=2))
    assert d.cues[0] == "series" and "Cues: series (trust 0.8" in d.reasoning
