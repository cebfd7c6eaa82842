"""The floor-plan format: loading, schema and semantic errors, built-in worlds, hospital layout."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from scipy import ndimage

from reasonnav.sim import layout
from reasonnav.sim.floorplan import (
    FloorPlan,
    FloorPlanError,
    arrow_yaw,
    dump_floorplan,
    list_worlds,
    load_floorplan,
    plan_from_data,
    rooms_in_text,
    validate_plan,
)
from reasonnav.sim.generator import sign_direction_problems

WORLDS = Path(__file__).resolve().parents[1] / "sim" / "worlds"


def _small() -> dict[str, Any]:
    return yaml.safe_load((WORLDS / "small.yaml").read_text())


def _two_floor() -> dict[str, Any]:
    return yaml.safe_load((WORLDS / "two_floor.yaml").read_text())


def _write(tmp_path: Path, data: dict[str, Any], name: str = "bad.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def _error(tmp_path: Path, data: dict[str, Any]) -> str:
    path = _write(tmp_path, data)
    with pytest.raises(FloorPlanError) as info:
        load_floorplan(path)
    msg = str(info.value)
    print(msg)
    assert "bad.yaml" in msg
    return msg


def test_builtin_worlds_load_and_validate() -> None:
    names = list_worlds()
    assert {"hospital", "small", "two_floor", "nosigns"} <= set(names)
    for name in names:
        plan = load_floorplan(name)
        assert isinstance(plan, FloorPlan)
        validate_plan(plan)
        assert sign_direction_problems(plan) == [], name


def test_load_by_path_json_and_roundtrip(tmp_path: Path) -> None:
    plan = load_floorplan(WORLDS / "small.yaml")
    assert plan == load_floorplan(str(WORLDS / "small.yaml")) == load_floorplan("small")
    for suffix in (".yaml", ".json"):
        out = tmp_path / f"copy{suffix}"
        dump_floorplan(plan, out)
        assert load_floorplan(out) == plan
    assert json.loads((tmp_path / "copy.json").read_text())["name"] == "small"


def test_unknown_source_names_builtins(tmp_path: Path) -> None:
    with pytest.raises(FloorPlanError, match="built-in worlds: .*hospital"):
        load_floorplan("no_such_world")
    with pytest.raises(FloorPlanError, match="no such floor-plan file"):
        load_floorplan(tmp_path / "missing.yaml")


def test_syntax_errors(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nfloors: [\n")
    with pytest.raises(FloorPlanError, match=r"bad.yaml: .*invalid YAML at line"):
        load_floorplan(bad)
    bad_json = tmp_path / "bad.json"
    bad_json.write_text("{")
    with pytest.raises(FloorPlanError, match="invalid JSON"):
        load_floorplan(bad_json)
    bad.write_text("- 1\n- 2\n")
    with pytest.raises(FloorPlanError, match="top level must be a mapping"):
        load_floorplan(bad)


def test_unknown_key(tmp_path: Path) -> None:
    d = _small()
    d["floors"][0]["rooms"][3]["colour"] = "red"
    msg = _error(tmp_path, d)
    assert "floors[0] (floor 1).rooms[3] (room 104).colour" in msg and "unknown key 'colour'" in msg


def test_wrong_type_and_missing_field(tmp_path: Path) -> None:
    d = _small()
    d["floors"][0]["rooms"][1]["rect"] = "big"
    del d["floors"][0]["npcs"][0]["role"]
    d["start"]["x"] = "left"
    msg = _error(tmp_path, d)
    assert "rooms[1] (room 103).rect" in msg
    assert "npcs[0] (npc N1).role: required field is missing" in msg
    assert "start.x" in msg
    assert "3 problems" in msg


def test_sign_without_rows(tmp_path: Path) -> None:
    d = _small()
    d["floors"][0]["signs"][0]["rows"] = []
    msg = _error(tmp_path, d)
    assert "signs[0] (sign S1).rows: a sign needs at least one row" in msg


@pytest.mark.parametrize(
    ("mutate", "expected"),
    [
        (
            lambda d: d["floors"][0]["rooms"][2].update(rect=[5.0, -4.2, 1.0, -0.2]),
            "rooms[2] (room 102).rect: x_min must be < x_max",
        ),
        (
            lambda d: d["floors"][0]["rooms"][0].update(rect=[1.0, 2.0, 5.0, 6.6]),
            "rooms[0] (room 101).rect: overlaps floors[0] (floor 1).corridors[0] (corridor C1)",
        ),
        (
            lambda d: d["floors"][0]["rooms"][1].update(rect=[4.0, 2.6, 8.0, 6.6]),
            "rooms[1] (room 103).rect: overlaps floors[0] (floor 1).rooms[0] (room 101)",
        ),
        (
            lambda d: d["floors"][0]["rooms"][3].update(rect=[6.5, -4.2, 10.5, -0.6]),
            "rooms[3] (room 104).door: door on the north wall",
        ),
        (
            lambda d: d["floors"][0]["rooms"][3]["door"].update(wall="south"),
            "rooms[3] (room 104).door: door on the south wall",
        ),
        (
            lambda d: d["floors"][0]["rooms"][0]["door"].update(offset=3.8),
            "rooms[0] (room 101).door: door (offset 3.8 m, width 1.0 m) does not fit",
        ),
        (
            lambda d: d["floors"][0]["rooms"][3].update(number="101"),
            "rooms[3] (room 101).number: duplicate room number '101'",
        ),
        (lambda d: d["floors"][0]["posters"][0].update(id="S1"), "posters[0] (poster S1).id: duplicate id 'S1'"),
        (
            lambda d: d["floors"][0]["npcs"][0].update(pos=[6.0, 2.5]),
            "npcs[0] (npc N1).pos: (6.0, 2.5) is not inside a corridor or room",
        ),
        (
            lambda d: d["floors"][0]["npcs"][0].update(pos=[9.0, 0.1]),
            "npcs[0] (npc N1).pos: (9.0, 0.1) is closer than 0.25 m to a wall",
        ),
        (
            lambda d: d["floors"][0]["signs"][0].update(pos=[5.75, 2.5]),
            "signs[0] (sign S1).pos: (5.75, 2.5) is not inside a corridor or room",
        ),
        (
            lambda d: d["floors"][0]["signs"][0].update(facing=90.0),
            "signs[0] (sign S1).facing: face (90.0 deg) points into a wall",
        ),
        (
            lambda d: d["floors"][0]["posters"][0].update(pos=[20.0, 1.0]),
            "posters[0] (poster P1).pos: (20.0, 1.0) is not inside a corridor or room",
        ),
        (lambda d: d["start"].update(x=-2.0), "start.x: start (-2.0, 1.2) is not in free space"),
        (lambda d: d["start"].update(floor=7), "start.floor: floor 7 does not exist"),
        (lambda d: d["staff"].update({"Dr. Who": "999"}), "staff.Dr. Who: names unknown room '999'"),
        (lambda d: d["floors"][0]["npcs"][0]["knows"].append("999"), "npcs[0] (npc N1).knows[4]: unknown room '999'"),
        (
            lambda d: d["floors"][0]["corridors"].append({"id": "C2", "rect": [30.0, 0.0, 40.0, 2.4]}),
            "corridors[1] (corridor C2).rect: not joined to the rest of the corridors",
        ),
        (
            lambda d: d["floors"].append(copy.deepcopy(d["floors"][0])),
            "floors[1] (floor 1).level: duplicate floor level 1",
        ),
    ],
)
def test_semantic_errors(tmp_path: Path, mutate: Any, expected: str) -> None:
    d = _small()
    mutate(d)
    assert expected in _error(tmp_path, d)


@pytest.mark.parametrize(
    ("mutate", "expected"),
    [
        (
            lambda d: d["elevators"][0].update(floors=[1, 2, 5]),
            "elevators[0] (elevator E1).floors: serves floor 5, which does not exist",
        ),
        (
            lambda d: d["elevators"][0].update(rect=[12.6, 0.2, 14.6, 2.2]),
            "elevators[0] (elevator E1).door: door on the west wall does not open onto a corridor on floor 1",
        ),
        (
            lambda d: d["elevators"][0].update(rect=[8.0, 3.0, 10.0, 5.0], door={"wall": "south", "offset": 1.0}),
            "elevators[0] (elevator E1).rect: overlaps floors[0] (floor 1).rooms[1] (room 103)",
        ),
        (
            lambda d: d["floors"][1]["corridors"][0].update(rect=[0.0, 0.0, 11.0, 2.4]),
            "elevators[0] (elevator E1).door: door on the west wall does not open onto a corridor on floor 2",
        ),
        (lambda d: d["elevators"][0].update(floors=[1]), "elevators[0] (elevator E1).floors"),
    ],
)
def test_elevator_errors(tmp_path: Path, mutate: Any, expected: str) -> None:
    d = _two_floor()
    mutate(d)
    assert expected in _error(tmp_path, d)


def test_validate_plan_in_memory_source() -> None:
    plan = load_floorplan("small")
    plan.floors[0].rooms[0].rect = (1.0, 2.0, 5.0, 6.6)
    with pytest.raises(FloorPlanError, match=r"^<memory>: floors\[0\] \(floor 1\)\.rooms\[0\] \(room 101\)\.rect"):
        validate_plan(plan)
    with pytest.raises(FloorPlanError, match=r"^mine: "):
        validate_plan(plan, source="mine")
    with pytest.raises(FloorPlanError, match="name: required field is missing"):
        plan_from_data({"floors": []})


def test_arrow_yaw_convention() -> None:
    # A sign facing south is read by a viewer looking north.
    assert arrow_yaw(-90.0, "forward") == pytest.approx(90.0)
    assert arrow_yaw(-90.0, "backwards") == pytest.approx(-90.0)
    assert arrow_yaw(-90.0, "left") == pytest.approx(180.0)
    assert arrow_yaw(-90.0, "right") == pytest.approx(0.0)
    assert arrow_yaw(180.0, "left") == pytest.approx(90.0)


def test_rooms_in_text() -> None:
    nums = ["3001", "3002", "3010", "3011", "B201", "B215", "B230", "C201"]
    assert rooms_in_text("3001-3010 Reception", nums) == ["3001", "3002", "3010"]
    assert rooms_in_text("B201 - B220", nums) == ["B201", "B215"]
    assert rooms_in_text("3011, B230", nums) == ["3011", "B230"]
    assert rooms_in_text("Flu clinic 3-5 pm", nums) == []


def test_hospital_matches_the_paper() -> None:
    plan = load_floorplan("hospital")
    assert [f.level for f in plan.floors] == [3]
    floor = plan.floors[0]
    assert sorted(r.number for r in floor.rooms) == [str(n) for n in range(3001, 3042)]
    zones = {r.zone for r in floor.rooms}
    assert zones == {"consultation", "support", "examination", "reception", "waiting", "stairs", "public service"}
    assert len(floor.signs) == 4
    assert len(floor.npcs) == 11
    assert {n.role for n in floor.npcs} == {"doctor", "nurse", "patient"}
    assert len(floor.posters) >= 3
    bx0, by0, bx1, by1 = layout.plan_bounds(plan, margin=0.0)
    assert max(bx1 - bx0, by1 - by0) > 80.0
    assert len(floor.corridors) >= 3
    for c in floor.corridors:
        x0, y0, x1, y1 = c.rect
        assert min(x1 - x0, y1 - y0) == pytest.approx(2.4)
    for r in floor.rooms:
        x0, y0, x1, y1 = r.rect
        assert 3.0 <= min(x1 - x0, y1 - y0) and max(x1 - x0, y1 - y0) <= 6.0 + 1e-6, r.number
    # Staff directory: every entry is an office with that occupant.
    assert plan.staff["Dr. Lee"] == "3027"
    for name, number in plan.staff.items():
        assert plan.room(number)[1].occupant == name
    # Doctors know their own office; patients know the waiting and public service areas.
    for npc in floor.npcs:
        if npc.role == "doctor":
            assert plan.staff[npc.name] in npc.knows
        if npc.role == "patient":
            assert {plan.room(n)[1].zone for n in npc.knows} <= {"waiting", "public service"}
    # NPCs stand >= 0.6 m from walls; signs sit within 0.3 m of a wall or free-standing.
    free = layout.free_space(plan, 3, 0.05)
    mask, origin = free
    dist = ndimage.distance_transform_edt(mask) * 0.05
    for npc in floor.npcs:
        c = int((npc.pos[0] - origin[0]) / 0.05)
        r = int((npc.pos[1] - origin[1]) / 0.05)
        assert dist[r, c] >= 0.6 - 0.05, npc.id


def test_hospital_free_space_is_one_component() -> None:
    plan = load_floorplan("hospital")
    mask, _ = layout.free_space(plan, 3, resolution=0.05, doors=True)
    _, n = ndimage.label(mask)
    assert n == 1
    closed, _ = layout.free_space(plan, 3, resolution=0.05, doors=False)
    _, n_closed = ndimage.label(closed)
    assert n_closed == 41 + 1  # every room is its own pocket when doors are shut


def _straight_line_ok(plan: FloorPlan) -> list[str]:
    """Each row's rooms lie within 90 deg of the arrow's global direction, seen from the sign."""
    bad = []
    numbers = [r.number for f in plan.floors for r in f.rooms]
    for floor in plan.floors:
        for sign in floor.signs:
            for row in sign.rows:
                a = math.radians(arrow_yaw(sign.facing, row.arrow))
                for num in rooms_in_text(row.text, numbers):
                    room = plan.room(num)[1]
                    dx, dy, _ = layout.room_door_outside(room, plan.wall_thickness)
                    v = np.array([dx - sign.pos[0], dy - sign.pos[1]])
                    if float(v @ np.array([math.cos(a), math.sin(a)])) <= 0.0:
                        bad.append(f"{sign.id} {row.text} {num}")
    return bad


def test_hospital_sign_arrows_point_to_their_rooms() -> None:
    plan = load_floorplan("hospital")
    assert sign_direction_problems(plan) == []
    assert _straight_line_ok(plan) == []
    # Every room appears on every sign: the signs cover the whole floor.
    numbers = [r.number for r in plan.floors[0].rooms]
    for sign in plan.floors[0].signs:
        covered = {n for row in sign.rows for n in rooms_in_text(row.text, numbers)}
        assert covered == set(numbers), sign.id


def test_sign_checker_catches_wrong_arrows() -> None:
    plan = load_floorplan("hospital")
    s2 = plan.floors[0].signs[1]
    s2.rows[0].arrow = "left"  # consultation is up the wing behind the viewer, not to the left
    problems = sign_direction_problems(plan)
    assert problems and all(p.startswith("S2 row '3005-3016") for p in problems)
    plan = load_floorplan("hospital")
    plan.floors[0].signs[0].facing = 90.0  # turned around: left and right swap
    assert sign_direction_problems(plan)
    plan = load_floorplan("small")
    plan.floors[0].signs[0].rows[0].arrow = "right"
    assert any("101" in p for p in sign_direction_problems(plan))
    assert _straight_line_ok(plan)


def test_room_overlaps_are_found_by_the_sweep_as_by_every_pair() -> None:
    # 120 rooms scattered so that some overlap: plan_issues' sweep along x must report exactly the
    # pairs (and in the same order) that comparing every pair reports.
    from reasonnav.sim.floorplan import Corridor, Door, Floor, FloorPlan, Room, Start, plan_issues, rect_overlap

    rng = np.random.default_rng(3)
    rooms = []
    for i in range(120):
        x, y = float(rng.uniform(0, 60)), float(rng.uniform(3, 20))
        rooms.append(Room(number=str(100 + i), rect=(x, y, x + float(rng.uniform(2, 6)), y + 3.0),
                          door=Door(wall="south", offset=1.0)))
    plan = FloorPlan(name="o", floors=[Floor(level=1, corridors=[Corridor(id="C", rect=(0.0, 0.0, 70.0, 2.4))],
                                             rooms=rooms)], start=Start(floor=1, x=1.0, y=1.2))
    found = [(i.element, i.problem) for i in plan_issues(plan) if i.problem.startswith("overlaps floors")]
    expected = []
    for a in range(len(rooms)):
        for b in range(a + 1, len(rooms)):
            if rect_overlap(rooms[a].rect, rooms[b].rect):
                expected.append((b, a))
    assert len(expected) > 20
    assert len(found) == len(expected)
    for (element, problem), (b, a) in zip(found, expected, strict=True):
        assert f"room {rooms[b].number}" in element and f"room {rooms[a].number}" in problem, (element, problem)
