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
