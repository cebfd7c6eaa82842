"""Authoring checks (sim/validate.py): each check on a broken copy of a shipped world, compass signs, CLI."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml

from reasonnav.cli import main
from reasonnav.sim.floorplan import FloorPlanError, list_worlds, load_floorplan
from reasonnav.sim.validate import Finding, compass_of, validate_world

WORLDS = Path(__file__).resolve().parents[1] / "sim" / "worlds"
EXAMPLE = Path(__file__).resolve().parents[1] / "docs" / "examples" / "clinic.yaml"


def _world(name: str) -> dict[str, Any]:
    return yaml.safe_load((WORLDS / f"{name}.yaml").read_text(encoding="utf-8"))


def _write(tmp_path: Path, data: dict[str, Any], name: str = "broken.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def _found(path: Path, check: str) -> list[Finding]:
    report = validate_world(path)
    for f in report.findings:
        print(f.line())
    return [f for f in report.findings if f.check == check]


@pytest.mark.parametrize("name", list_worlds())
def test_shipped_worlds_have_no_errors(name: str) -> None:
    report = validate_world(name)
    assert report.plan is not None
    assert report.errors() == [], [f.line() for f in report.errors()]


def test_worked_example_in_the_docs_validates_strictly() -> None:
    report = validate_world(EXAMPLE)
    assert report.plan is not None
    assert report.errors(strict=True) == [], [f.line() for f in report.findings]
    # The example writes its signs by compass direction: they were converted to arrows on load.
    sign = report.plan.floors[0].signs[0]
    assert [compass_of(sign.facing, r.arrow) for r in sign.rows] == ["west", "east", "north"]
    assert [r.arrow for r in sign.rows] == ["right", "left", "backwards"]  # a viewer facing it looks south


def test_flipped_sign_arrow_is_an_error_naming_sign_row_and_fix(tmp_path: Path) -> None:
    data = _world("small")
    data["floors"][0]["signs"][0]["rows"][0]["arrow"] = "right"  # 101-102 are to the west (viewer's left)
    found = _found(_write(tmp_path, data), "sign arrows")
    assert len(found) == 1
    (f,) = found
    assert f.severity == "error"
    assert "sign S1" in f.element and "101-102" in f.element
    assert "101" in f.problem and "102" in f.problem
    assert "set this row's arrow to left" in f.fix and "west" in f.fix


def test_room_flush_with_corridor_has_no_wall(tmp_path: Path) -> None:
    data = _world("small")
    room = data["floors"][0]["rooms"][0]  # 101, rect [1.0, 2.6, 5.0, 6.6], corridor y_max 2.4
    room["rect"][1] = 2.4
    found = _found(_write(tmp_path, data), "walls")
    assert len(found) == 1
    f = found[0]
    assert f.severity == "error" and "room 101" in f.element and "corridor C1" in f.problem
    assert "no wall" in f.problem and "y_min to 2.6" in f.fix


def test_start_against_a_wall_and_inside_a_person(tmp_path: Path) -> None:
    data = _world("small")
    data["start"] = {"floor": 1, "x": 8.8, "y": 1.2, "yaw": 0.0}  # the nurse stands at (9.0, 1.2)
    found = validate_world(_write(tmp_path, data)).errors()  # loading already refuses a start in a person
    assert any("inside" in f.problem and "N1" in f.problem and f.fix for f in found), [f.line() for f in found]
    data["start"] = {"floor": 1, "x": 1.0, "y": 0.27, "yaw": 0.0}  # loads (0.25 m rule), body in the wall
    found = _found(_write(tmp_path, data), "clearance")
    assert any("robot's radius" in f.problem and f.severity == "error" for f in found)


def test_person_in_a_doorway_is_a_warning(tmp_path: Path) -> None:
    data = _world("small")
    data["floors"][0]["npcs"][0]["pos"] = [3.0, 2.1]  # in front of room 101's door (x 2.5-3.5 at y 2.4)
    found = _found(_write(tmp_path, data), "clearance")
    assert [f.severity for f in found] == ["warning"] and "doorway of room 101" in found[0].problem


def test_floor_without_elevator_and_unreachable_rooms(tmp_path: Path) -> None:
    data = _world("two_floor")  # add a copy of floor 2 as floor 3, which no elevator serves
    third = yaml.safe_load(yaml.safe_dump(data["floors"][1]))
    third["level"] = 3
    for r in third["rooms"]:
        r["number"] = "3" + r["number"][1:]
    for i, s in enumerate(third.get("signs", [])):
        s["id"] = f"F3_sign{i}"
        for row in s["rows"]:
            row["text"] = row["text"].replace("20", "30")
    for i, n in enumerate(third.get("npcs", [])):
        n["id"] = f"F3_npc{i}"
        n["knows"] = [k.replace("20", "30", 1) for k in n.get("knows", [])]
    for i, p in enumerate(third.get("posters", [])):
        p["id"] = f"F3_poster{i}"
    for c in third["corridors"]:
        c["id"] = c["id"] + "_3"
    data["floors"].append(third)
    found = _found(_write(tmp_path, data), "connectivity")
    assert any("floor 3" in f.element and "no elevator serves" in f.problem for f in found)
    assert sum("cannot reach this room" in f.problem for f in found) == len(third["rooms"])


def test_narrow_corridor_makes_rooms_unreachable(tmp_path: Path) -> None:
    data = _world("small")
    # Split the corridor with a 0.4 m wide neck: loads (corridors join), but the 0.6 m robot cannot pass.
    data["floors"][0]["corridors"] = [
        {"id": "W", "rect": [0.0, 0.0, 5.8, 2.4]},
        {"id": "neck", "rect": [5.7, 1.0, 6.4, 1.4]},
        {"id": "E", "rect": [6.3, 0.0, 12.0, 2.4]},
    ]
    data["floors"][0]["signs"] = []
    data["floors"][0]["posters"] = []
    found = _found(_write(tmp_path, data), "connectivity")
    unreachable = {f.element.split("(room ")[1].rstrip(")") for f in found}
    assert unreachable == {"103", "104"}  # east of the neck; the start is at x = 1.0


def test_agent_warnings_floor_digits_sign_rows_and_plates(tmp_path: Path) -> None:
    data = _world("two_floor")
    data["floors"][0]["rooms"][0]["number"] = "503"  # on floor 1
    data["staff"] = {k: v for k, v in data.get("staff", {}).items() if v != data["floors"][0]["rooms"][0]["number"]}
    data["floors"][0]["rooms"][1]["label"] = ""
    rooms = [r["number"] for r in data["floors"][0]["rooms"]]
    for n in data["floors"][0].get("npcs", []):
        n["knows"] = [k for k in n.get("knows", []) if k in rooms or not k.startswith("1")]
    data["floors"][0]["signs"] = [{"id": "dept", "pos": [5.75, 2.25], "facing": -90.0,
                                   "rows": [{"arrow": "left", "text": "Radiology"}]}]
    path = _write(tmp_path, data)
    try:
        load_floorplan(path)
    except FloorPlanError as exc:  # the test's own edit must keep the plan loadable
        pytest.fail(str(exc))
    found = _found(path, "agent")
    assert all(f.severity == "warning" for f in found)
    text = "\n".join(f.line() for f in found)
    assert "room 503" in text and "floor 5" in text
    assert "no label plate" in text
    assert "'Radiology' has no room number or range" in text
    # --strict turns these warnings into errors (exit 2); without it the plan is valid (exit 0).
    assert main(["world", "validate", str(path)]) == 0
    assert main(["world", "validate", "--strict", str(path)]) == 2


def test_loading_errors_are_listed_with_fixes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = _world("small")
    data["floors"][0]["rooms"][0]["rect"] = [1.0, 1.0, 5.0, 6.6]  # overlaps the corridor
    path = _write(tmp_path, data)
    report = validate_world(path)
    assert report.plan is None
    (err,) = report.errors()
    assert "room 101" in err.element and "overlaps" in err.problem and err.fix
    assert main(["world", "validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert "broken.yaml: INVALID" in err and "fix:" in err and "Traceback" not in err


def test_compass_signs_convert_to_arrows_and_reject_slanted_signs(tmp_path: Path) -> None:
    data = _world("small")
    sign = data["floors"][0]["signs"][0]  # faces south (-90): a viewer looks north, left = west
    arrows = [r["arrow"] for r in sign.pop("rows")]
    sign["west"] = ["101-102"]
    sign["east"] = ["103-104"]
    plan = load_floorplan(_write(tmp_path, data))
    rows = plan.floors[0].signs[0].rows
    assert [(r.arrow, r.text) for r in rows] == [(arrows[0], "101-102"), (arrows[1], "103-104")]
    assert validate_world(tmp_path / "broken.yaml").errors() == []
    sign["facing"] = 45.0
    with pytest.raises(FloorPlanError, match="no arrow pointing west"):
        load_floorplan(_write(tmp_path, data))


def test_cli_validate_prints_each_problem_once_per_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = _world("small")
    data["floors"][0]["signs"][0]["rows"][1]["arrow"] = "left"
    assert main(["world", "validate", str(_write(tmp_path, data))]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].endswith("INVALID, 1 error(s)")
    assert lines[1].strip().startswith("ERROR   [sign arrows]") and "(fix: set this row's arrow to right" in lines[1]
    assert main(["world", "validate", "hospital"]) == 0
    assert "valid" in capsys.readouterr().out
