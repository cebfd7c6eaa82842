"""The seeded floor-plan generator: always valid, deterministic, signs correct by route."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from scipy import ndimage

from reasonnav.sim import layout
from reasonnav.sim.floorplan import load_floorplan, rooms_in_text, validate_plan
from reasonnav.sim.generator import generate, main, sign_direction_problems

CASES = [
    (seed, rooms, floors, wings)
    for seed, (rooms, floors, wings) in enumerate(
        [
            (40, 1, None),
            (12, 1, 0),
            (8, 1, None),
            (30, 1, 1),
            (60, 1, 3),
            (90, 2, None),
            (24, 2, 1),
            (210, 3, None),
            (45, 1, 2),
            (16, 2, 0),
            (75, 1, 4),
            (120, 2, 3),
            (33, 3, None),
            (50, 1, None),
            (6, 2, None),
            (100, 1, 5),
            (20, 1, 1),
            (64, 4, None),
            (36, 1, 2),
            (80, 2, 2),
        ]
    )
]


@pytest.mark.parametrize(("seed", "rooms", "floors", "wings"), CASES)
def test_generated_plans_validate_and_signs_are_right(seed: int, rooms: int, floors: int, wings: int | None) -> None:
    plan = generate(seed, rooms=rooms, floors=floors, wings=wings)
    validate_plan(plan)
    assert sum(len(f.rooms) for f in plan.floors) == rooms
    assert [f.level for f in plan.floors] == list(range(1, floors + 1))
    if floors > 1:
        assert plan.elevators and all(e.floors == list(range(1, floors + 1)) for e in plan.elevators)
    else:
        assert not plan.elevators
    numbers = [r.number for f in plan.floors for r in f.rooms]
    for floor in plan.floors:
        assert floor.signs and floor.npcs and floor.posters
        if wings is not None and wings > 0 and len(floor.rooms) >= 3 * wings:
            assert len(floor.corridors) == wings + 1
        # Every sign covers every room of its floor, each row naming rooms it points to.
        for sign in floor.signs:
            covered = {n for row in sign.rows for n in rooms_in_text(row.text, numbers)}
            assert covered == {r.number for r in floor.rooms}, sign.id
        # Every room is reachable with doors open, and no room leaks with doors shut.
        mask, _ = layout.free_space(plan, floor.level, resolution=0.1)
        assert ndimage.label(mask)[1] == 1
        closed, _ = layout.free_space(plan, floor.level, resolution=0.1, doors=False, elevators=False)
        assert ndimage.label(closed)[1] == len(floor.rooms) + 1
    assert sign_direction_problems(plan) == []
    for name, number in plan.staff.items():
        assert plan.room(number)[1].occupant == name


def test_deterministic_by_seed() -> None:
    a = generate(7, rooms=50, floors=2)
    b = generate(7, rooms=50, floors=2)
    c = generate(8, rooms=50, floors=2)
    assert a == b
    assert a != c


def test_big_building_and_numbering_variety() -> None:
    plan = generate(3, rooms=240, floors=3)
    assert sum(len(f.rooms) for f in plan.floors) == 240
    schemes = set()
    for seed in range(12):
        p = generate(seed, rooms=40)
        nums = [r.number for r in p.floors[0].rooms]
        schemes.add("letters" if any(re.match(r"[A-Z]\d", n) for n in nums) else "digits")
    assert schemes == {"letters", "digits"}


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="floors must be"):
        generate(1, floors=0)
    with pytest.raises(ValueError, match="at least 2 per floor"):
        generate(1, rooms=3, floors=2)
    with pytest.raises(ValueError, match="wings must be"):
        generate(1, wings=-1)


def test_cli_writes_a_loadable_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "b.yaml"
    assert main(["--seed", "5", "--rooms", "30", "--floors", "2", "--wings", "1", "--out", str(out)]) == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith(f"wrote {out}") and "30 rooms" in line and "2 floor(s)" in line
    assert load_floorplan(out) == generate(5, rooms=30, floors=2, wings=1)
    assert main(["--seed", "5", "--out", str(tmp_path / "b.txt")]) == 2
    assert main(["--seed", "5", "--rooms", "1", "--out", str(out)]) == 2
    assert "at least 2 per floor" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "--rooms" in capsys.readouterr().out


# -- building styles ---------------------------------------------------------------------------

from reasonnav.labels import parse_label  # noqa: E402
from reasonnav.sim.generator import STYLES  # noqa: E402

_FORMATS = {
    "letters": r"[A-Z]\d{3,4}",
    "dashed": r"[A-Z]-\d{3,4}",
    "blocks": r"\d{1,2}-\d{3,4}",
    "partial": r"\d{1,2}-\d{3,4}",
    "dotted": r"\d\.\d{3}",
    "suffix": r"\d{3,4}A?",
    "rooms": r"\d{2,3}",
    "uwings": r"[A-Z]\d{3,4}",
    "lobby": r"[A-Z]-\d{3,4}",
}


@pytest.mark.parametrize("style", [s for s in STYLES if s != "classic"])
@pytest.mark.parametrize(("seed", "rooms", "floors", "wings"), [(501, 16, 1, None), (502, 40, 1, None),
                                                                 (503, 60, 3, 1), (504, 210, 1, None)])
def test_styles_validate_and_signs_are_right(style: str, seed: int, rooms: int, floors: int, wings: int | None) -> None:
    plan = generate(seed, rooms=rooms, floors=floors, wings=wings, style=style)
    validate_plan(plan)
    assert sign_direction_problems(plan) == []
    numbers = [r.number for f in plan.floors for r in f.rooms]
    assert len(set(numbers)) == len(numbers) == rooms
    labels = [parse_label(n) for n in numbers]
    assert all(lab is not None for lab in labels), numbers
    if style in _FORMATS:
        assert all(re.fullmatch(_FORMATS[style], n) for n in numbers), numbers[:10]
    # Every label names its own room (no two rooms share a canonical key).
    assert len({lab.key for lab in labels}) == rooms
    for floor in plan.floors:
        if STYLES[style].signs == "none":
            assert not floor.signs
            continue
        for sign in floor.signs:
            if STYLES[style].signs == "departments":
                # Rows name departments: every department of the floor, each in one direction.
                depts = [r.text for r in sign.rows if r.text != "Elevator"]
                assert sorted(depts) == sorted({r.zone for r in floor.rooms}), sign.id
            else:
                covered = {n for row in sign.rows for n in rooms_in_text(row.text, numbers)}
                assert covered == {r.number for r in floor.rooms}, (sign.id, [r.text for r in sign.rows])
            elevator_rows = [r for r in sign.rows if r.text == "Elevator"]
            assert len(elevator_rows) == (1 if floors > 1 and STYLES[style].elevator_rows else 0)
    if style == "rooms":
        assert all(r.label_text == f"Room {r.number}" for f in plan.floors for r in f.rooms)
    elif style not in ("suffix",):
        # Floor-carrying formats say the floor the room is on.
        assert all(parse_label(r.number).floor == f.level for f in plan.floors for r in f.rooms)


def test_style_numbering_patterns() -> None:
    # Descending: along the spine the numbers fall as x grows; U wings: a wing's numbers go out on
    # one side and come back on the other.
    plan = generate(601, rooms=40, floors=1, wings=0, style="descending")
    spine = sorted(plan.floors[0].rooms, key=lambda r: r.rect[0] + r.door.offset)
    nums = [parse_label(r.number).number for r in spine if r.rect[1] > 0]
    assert nums == sorted(nums, reverse=True)
    plan = generate(602, rooms=40, floors=1, style="suffix")
    assert any(r.number.endswith("A") for r in plan.floors[0].rooms)


def test_lobby_elevator_is_off_the_spine() -> None:
    plan = generate(603, rooms=60, floors=3, wings=2, style="lobby")
    (elevator,) = plan.elevators
    spine = plan.floors[0].corridors[0].rect
    # The car stands beyond the end of the last wing, far from the spine corridor.
    assert elevator.rect[1] > spine[3] + 3.0 or elevator.rect[3] < spine[1] - 3.0


def test_partial_knowledge_people_know_less() -> None:
    full = generate(604, rooms=40, floors=1, style="dashed")
    partial = generate(604, rooms=40, floors=1, style="partial")

    def nurse_knows(plan) -> float:
        nurses = [n for n in plan.floors[0].npcs if n.role == "nurse"]
        return sum(len(n.knows) for n in nurses) / max(len(nurses), 1)

    assert nurse_knows(partial) < nurse_knows(full)


def test_unknown_style_is_a_clear_error(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="unknown style"):
        generate(1, style="gothic")
    with pytest.raises(SystemExit) as exc:
        main(["--seed", "1", "--style", "gothic", "--out", str(tmp_path / "x.yaml")])
    assert exc.value.code == 2
    assert main(["--seed", "1", "--style", "dotted", "--out", str(tmp_path / "x.yaml")]) == 0
    assert load_floorplan(tmp_path / "x.yaml").floors[0].rooms[0].number == "1.001"
