"""Simulated people: knowledge bases, generated directions relative to the robot, wrong info, leaving."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reasonnav.sim.floorplan import Corridor, Door, Elevator, Floor, FloorPlan, Npc, Room, Start
from reasonnav.sim.layout import free_space
from reasonnav.sim.npc import DONT_KNOW, NO_THANKS, NpcError, People, RouteFinder
from reasonnav.types import Pose2D

WHERE = "Hi, I am a delivery robot! Do you know where {goal} is?"
WHICH = "Hi, I am a delivery robot! Do you know which room # {goal} is in?"
TASK = "Hi, I am a delivery robot! How can I help you?"
EAST, NORTH, WEST = 0.0, math.pi / 2, math.pi


def _room(number: str, rect, wall: str, offset: float, zone: str, occupant: str | None = None) -> Room:
    return Room(number=number, rect=rect, door=Door(wall=wall, offset=offset), zone=zone, occupant=occupant)


def _plan(wrong_rate: float = 1.0) -> FloorPlan:
    """An L-shaped floor 1 (main corridor y 0..2.4, x 0..30; a wing x 20..22.4 running north) and a floor 2.

    Floor 1 doors on the main corridor: north side 101 x=3, 103 x=8, 105 x=13, 107 x=17.5; south side
    102 x=3, 104 x=8, 106 x=13. In the wing: 111 (y=9) and 113 (y=13.2) on its west side, 112 (y=9) east.
    """
    f1_rooms = [
        _room("101", (1.0, 2.6, 5.0, 6.6), "south", 2.0, "consultation"),
        _room("103", (6.0, 2.6, 10.0, 6.6), "south", 2.0, "consultation", occupant="Dr. Lee"),
        _room("105", (11.0, 2.6, 15.0, 6.6), "south", 2.0, "waiting"),
        _room("107", (15.2, 2.6, 19.8, 6.6), "south", 2.3, "waiting"),
        _room("102", (1.0, -4.2, 5.0, -0.2), "north", 2.0, "examination"),
        _room("104", (6.0, -4.2, 10.0, -0.2), "north", 2.0, "examination"),
        _room("106", (11.0, -4.2, 15.0, -0.2), "north", 2.0, "examination"),
        _room("111", (16.0, 7.0, 19.8, 11.0), "east", 2.0, "consultation"),
        _room("113", (16.0, 11.2, 19.8, 15.2), "east", 2.0, "consultation"),
        _room("112", (22.6, 7.0, 26.6, 11.0), "west", 2.0, "public service"),
    ]
    npcs = [
        Npc(id="N1", name="Nurse Kim", role="nurse", pos=(4.0, 1.2), yaw=180.0, knows=["105", "111", "201"]),
        Npc(id="D1", name="Dr. Lee", role="doctor", pos=(8.0, 1.2), yaw=180.0, knows=["103"]),
        Npc(id="P1", name="Ada", role="patient", pos=(12.0, 1.2), yaw=180.0, knows=["102"]),
        Npc(id="W1", name="Nurse Ray", role="nurse", pos=(25.0, 1.2), yaw=180.0, knows=["105"],
            wrong_info_rate=wrong_rate),
        Npc(id="L1", name="Ben", role="patient", pos=(28.0, 1.2), yaw=180.0, walks_away_after=30.0),
    ]  # fmt: skip
    return FloorPlan(
        name="people_test",
        floors=[
            Floor(
                level=1,
                corridors=[
                    Corridor(id="main", rect=(0.0, 0.0, 30.0, 2.4)),
                    Corridor(id="wing", rect=(20.0, 2.4, 22.4, 20.0)),
                ],
                rooms=f1_rooms,
                npcs=npcs,
            ),
            Floor(
                level=2,
                corridors=[Corridor(id="main2", rect=(0.0, 0.0, 30.0, 2.4))],
                rooms=[_room("201", (1.0, 2.6, 5.0, 6.6), "south", 2.0, "consultation")],
                npcs=[Npc(id="N2", name="Nurse Lin", role="nurse", pos=(3.0, 1.2), knows=["201"])],
            ),
        ],
        elevators=[
            Elevator(
                id="E1", rect=(24.0, -2.4, 26.0, -0.2), door=Door(wall="north", offset=1.0, width=1.2), floors=[1, 2]
            )
        ],
        staff={"Dr. Lee": "103", "Dr. Cho": "113"},
        start=Start(floor=1, x=2.0, y=1.2),
    )  # fmt: skip


@pytest.fixture(scope="module")
def plan() -> FloorPlan:
    return _plan()


def _ask(people: People, npc: str, question: str, x: float, y: float, yaw: float, level: int = 1, t: float = 1.0):
    text = people.answer(npc, question, Pose2D(x, y, yaw), level, t)
    return text, people.log[-1]


def test_plan_is_valid(plan):
    from reasonnav.sim import floorplan

    if hasattr(floorplan, "validate_plan"):
        floorplan.validate_plan(plan)


def test_nurse_directions_straight_ahead_count_doors(plan):
    people = People(plan, seed=0)
    text, log = _ask(people, "N1", WHERE.format(goal="Room 105"), 2.0, 1.2, EAST)
    print(text)
    assert "straight" in text.lower()
    assert "third door on your left" in text
    assert "right" not in text
    assert log["kind"] == "where" and log["target"] == "room:105" and log["true"] and log["knew"]
    assert 10.0 < log["route_length"] < 13.0


def test_directions_are_relative_to_the_robot_facing(plan):
    people = People(plan, seed=0)
    text, _ = _ask(people, "N1", WHERE.format(goal="room 105"), 2.0, 1.2, WEST)
    print(text)
    assert "turn around" in text.lower()
    assert "third door on your left" in text
    text, _ = _ask(people, "N1", WHERE.format(goal="105"), 2.0, 1.2, NORTH)
    print(text)
    assert text.lower().startswith(("turn right", "go to your right", "head right"))


def test_route_with_a_turn_into_the_wing(plan):
    people = People(plan, seed=3)
    text, log = _ask(people, "N1", WHERE.format(goal="Room 111"), 2.0, 1.2, EAST)
    print(text)
    low = text.lower()
    assert "straight" in low and ("turn left" in low or "take a left" in low)
    assert "first door on your left" in low
    assert "right" not in low
    assert 25.0 < log["route_length"] < 30.0


def test_patient_knows_own_rooms_and_public_areas_only(plan):
    people = People(plan, seed=1)
    text, log = _ask(people, "P1", WHERE.format(goal="Room 102"), 11.0, 1.2, EAST)
    print(text)
    assert "turn around" in text.lower() and "second door on your left" in text and log["knew"]
    text, log = _ask(people, "P1", WHERE.format(goal="the public service area"), 11.0, 1.2, EAST)
    print(text)
    assert text.startswith("The public service area is") and "straight ahead" in text and log["knew"]
    text, log = _ask(people, "P1", WHERE.format(goal="Room 105"), 11.0, 1.2, EAST)
    assert text in DONT_KNOW and not log["knew"] and log["true"]
    text, _ = _ask(people, "P1", WHERE.format(goal="the examination area"), 11.0, 1.2, EAST)
    assert text in DONT_KNOW
    text, _ = _ask(people, "P1", WHICH.format(goal="Dr. Cho"), 11.0, 1.2, EAST)
    assert text in DONT_KNOW


def test_doctor_knows_staff_exactly_and_zones_approximately(plan):
    people = People(plan, seed=2)
    # Facing north: the public service area (east, then up the wing) is to the robot's right.
    text, log = _ask(people, "D1", WHERE.format(goal="the public service area"), 9.0, 1.2, NORTH)
    print(text)
    assert text.startswith("The public service area is") and "right" in text and "left" not in text
    assert log["target"] == "zone:public service"
    text, log = _ask(people, "D1", WHERE.format(goal="Dr. Cho"), 9.0, 1.2, EAST)
    print(text)
    low = text.lower()
    assert ("turn left" in low or "take a left" in low) and "second door on your left" in low
    assert log["target"] == "staff:Dr. Cho"
    text, _ = _ask(people, "D1", WHICH.format(goal="Dr. Cho"), 9.0, 1.2, EAST)
    assert "113" in text and "Dr. Cho" in text
    # A room that is nobody's office: the doctor only knows its zone.
    text, _ = _ask(people, "D1", WHERE.format(goal="Room 111"), 9.0, 1.2, EAST)
    print(text)
    assert "consultation area" in text and "straight ahead" in text


def test_directory_answers(plan):
    people = People(plan, seed=0)
    text, log = _ask(people, "N1", WHICH.format(goal="Dr. Lee"), 2.0, 1.2, EAST)
    assert "103" in text and "Dr. Lee" in text and log["kind"] == "which_room" and log["knew"]
    text, _ = _ask(people, "N1", WHICH.format(goal="Dr. Nobody"), 2.0, 1.2, EAST)
    assert text in DONT_KNOW
    text, _ = _ask(people, "N1", WHICH.format(goal="the waiting area"), 2.0, 1.2, EAST)
    assert "105" in text and "107" in text


def test_task_question(plan):
    text, log = _ask(People(plan, seed=0), "N1", TASK, 2.0, 1.2, EAST)
    assert text in NO_THANKS and log["kind"] == "task"
    text, log = _ask(People(plan, seed=0, task_goal="Room 113"), "N1", TASK, 2.0, 1.2, EAST)
    assert "room 113" in text and log["target"] == "room:113"
    text, _ = _ask(People(plan, seed=0, task_goal="Dr. Cho"), "P1", TASK, 11.0, 1.2, EAST)
    assert "Dr. Cho" in text


def test_wrong_info_is_wrong_and_logged():
    wrong = People(_plan(wrong_rate=1.0), seed=4)
    truth = People(_plan(wrong_rate=0.0), seed=4)
    q = WHERE.format(goal="Room 105")
    t_true, l_true = _ask(truth, "W1", q, 24.0, 1.2, EAST)
    t_wrong, l_wrong = _ask(wrong, "W1", q, 24.0, 1.2, EAST)
    print(t_true, "|", t_wrong)
    assert l_true["true"] and l_true["corruption"] is None
    assert "turn around" in t_true.lower() and "second door on your right" in t_true
    assert not l_wrong["true"]
    if l_wrong["corruption"] == "mirror_left_right":
        assert "on your left" in t_wrong and "on your right" not in t_wrong
    else:
        assert l_wrong["corruption"] == "flip_ahead_behind"
        assert "turn around" not in t_wrong.lower() and "straight" in t_wrong.lower()
    # A "don't know" is never counted as wrong information.
    text, log = _ask(wrong, "W1", WHERE.format(goal="Room 999"), 24.0, 1.2, EAST)
    assert text in DONT_KNOW and log["true"]


def test_wrong_info_rate_is_roughly_honoured():
    plan = _plan(wrong_rate=0.3)
    people = People(plan, seed=11)
    for i in range(200):
        people.answer("W1", WHERE.format(goal="Room 105"), Pose2D(24.0, 1.2, EAST), 1, float(i))
    wrong = sum(1 for e in people.log if not e["true"])
    assert 35 <= wrong <= 85  # 60 expected; binomial sd ~6.5


def test_leaving_people_walk_away_and_stop_answering(plan):
    people = People(plan, seed=0)
    text, _ = _ask(people, "L1", WHERE.format(goal="the waiting area"), 27.0, 1.2, EAST, t=10.0)
    assert text.startswith("The waiting area is") and "behind you" in text
    people.update(31.0)
    st = people.state("L1")
    assert st.present and math.hypot(st.pos[0] - 28.0, st.pos[1] - 1.2) == pytest.approx(1.0, abs=0.05)
    text, log = _ask(people, "L1", WHERE.format(goal="the waiting area"), 27.0, 1.2, EAST, t=31.0)
    assert text == "" and not log["responded"] and log["reason_silent"] == "walking away"
    people.update(40.0)
    st = people.state("L1")
    assert not st.present
    assert 1.0 < math.hypot(st.pos[0] - 28.0, st.pos[1] - 1.2) <= 3.0
    assert "L1" in [s.id for s in people.at_floor(1)]
    assert "L1" not in [s.id for s in people.at_floor(1, present_only=True)]
    text, log = _ask(people, "L1", TASK, 27.0, 1.2, EAST, t=41.0)
    assert text == "" and log["reason_silent"] == "gone"


def test_silence_out_of_earshot_or_other_floor(plan):
    people = People(plan, seed=0)
    text, log = _ask(people, "N1", TASK, 20.0, 1.2, EAST)
    assert text == "" and log["reason_silent"] == "out of earshot"
    text, log = _ask(people, "N1", TASK, 3.0, 1.2, EAST, level=2)
    assert text == "" and log["reason_silent"] == "other floor"


def test_other_floor_points_to_the_elevator(plan):
    people = People(plan, seed=0)
    text, log = _ask(people, "N1", WHERE.format(goal="room 201"), 2.0, 1.2, EAST)
    print(text)
    assert "floor 2" in text and "elevator" in text and "straight ahead" in text
    assert 20.0 < log["route_length"] < 26.0
    # The nurse upstairs gives detailed directions on her own floor.
    text, _ = _ask(people, "N2", WHERE.format(goal="room 201"), 1.0, 1.2, EAST, level=2)
    assert "right here" in text.lower() or "first door on your left" in text


def test_question_understanding(plan):
    people = People(plan, seed=0)
    spoken, _ = _ask(people, "N1", "do you know where room one zero five is", 2.0, 1.2, EAST)
    assert "third door on your left" in spoken
    text, log = _ask(people, "N1", "Where is room 105?", 2.0, 1.2, EAST)
    assert log["target"] == "room:105" and "third door" in text
    text, log = _ask(people, "N1", WHERE.format(goal="Room 999"), 2.0, 1.2, EAST)
    assert text in DONT_KNOW and log["target"] is None
    text, log = _ask(people, "N1", "What a nice day.", 2.0, 1.2, EAST)
    assert log["kind"] == "other" and "understand" in text.lower() or "what do you mean" in text.lower()
    text, log = _ask(people, "N1", WHERE.format(goal="doctor lee"), 2.0, 1.2, EAST)
    assert log["target"] == "staff:Dr. Lee" and "second door on your left" in text


def test_errors(plan):
    people = People(plan)
    with pytest.raises(NpcError, match="no NPC 'X9'"):
        people.answer("X9", TASK, Pose2D(0, 0, 0), 1, 0.0)
    with pytest.raises(NpcError, match="question must be a string"):
        people.answer("N1", None, Pose2D(0, 0, 0), 1, 0.0)  # type: ignore[arg-type]
    bad = _plan()
    bad.floors[0].npcs[0].wrong_info_rate = 1.5
    with pytest.raises(NpcError, match="wrong_info_rate"):
        People(bad)


def test_seeded_wording_is_reproducible_and_varies_with_seed(plan):
    def answers(seed: int) -> list[str]:
        people = People(plan, seed=seed)
        out = []
        for goal in ("Room 105", "Room 111", "Dr. Lee", "Dr. Cho", "the waiting area", "Room 999"):
            out.append(people.answer("N1", WHERE.format(goal=goal), Pose2D(2.0, 1.2, EAST), 1, 1.0))
        return out

    assert answers(5) == answers(5)
    assert answers(5) != answers(6)


def test_route_finder_stays_in_free_space(plan):
    finder = RouteFinder(plan, 1)
    res = finder.route((2.0, 1.2), [(21.2, 15.0)])
    assert res is not None
    _, path, length = res
    assert length >= math.hypot(21.2 - 2.0, 15.0 - 1.2)
    mask, origin = free_space(plan, 1, resolution=0.1)
    cells = np.array([(int((y - origin[1]) / 0.1), int((x - origin[0]) / 0.1)) for x, y in path])
    assert mask[cells[:, 0], cells[:, 1]].all()
    assert finder.route((2.0, 1.2), [(50.0, 50.0)]) is None


def test_shipped_hospital_people_answer():
    from reasonnav.sim import floorplan

    if not hasattr(floorplan, "load_floorplan"):
        pytest.skip("load_floorplan is not written yet")
    try:
        plan = floorplan.load_floorplan("hospital")
    except Exception as exc:  # noqa: BLE001 - the world file belongs to another engineer
        pytest.skip(f"hospital world not loadable yet: {exc}")
    level = plan.floors[0].level
    people = People(plan, seed=0)
    states = people.at_floor(level)
    assert len(states) == sum(len(f.npcs) for f in plan.floors if f.level == level)
    room = next(iter(plan.staff.values()))
    name = next(iter(plan.staff))
    for st in states:
        pose = Pose2D(st.pos[0] + math.cos(st.yaw) * 1.2, st.pos[1] + math.sin(st.yaw) * 1.2, st.yaw + math.pi)
        text = people.answer(st.id, WHERE.format(goal=name), pose, level, 1.0)
        print(st.role, st.name, "->", text)
        assert text
        if st.role in ("doctor", "nurse"):
            assert text not in DONT_KNOW and people.log[-1]["route_length"] is not None
        text = people.answer(st.id, WHICH.format(goal=name), pose, level, 1.0)
        if st.role in ("doctor", "nurse"):
            assert room in text
