"""Inputs that used to blow up: YAML alias bombs, deep nesting, duplicate keys, booleans as numbers,
huge labels and coordinates, doors narrower than the robot, a start inside a person.

Each must give a clear, bounded error (``FloorPlanError`` / ``SuiteError``, exit code 2 on the
command line), never a traceback, a hang or gigabytes of memory.
"""

from __future__ import annotations

import copy
import json
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import pytest
import yaml

from reasonnav.sim.floorplan import (
    MAX_FILE_BYTES,
    MAX_TEXT,
    MIN_DOOR_WIDTH,
    FloorPlanError,
    _read_text,
    load_floorplan,
    load_yaml_bounded,
)

SMALL: dict[str, Any] = yaml.safe_load(_read_text("small")[1])

#: 2 KB of YAML whose expansion is 9**9 strings (the "billion laughs").
BOMB = 'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n' + "".join(
    f"{chr(98 + i)}: &{chr(98 + i)} [" + ",".join([f"*{chr(97 + i)}"] * 9) + "]\n" for i in range(8)
)


def _plan(tmp_path: Path, edit: Any, name: str = "p.yaml") -> Path:
    data = copy.deepcopy(SMALL)
    edit(data)
    f = tmp_path / name
    f.write_text(json.dumps(data) if name.endswith(".json") else yaml.safe_dump(data))
    return f


def _error(path: Path) -> str:
    with pytest.raises(FloorPlanError) as err:
        load_floorplan(path)
    text = str(err.value)
    assert len(text) < 5000, text[:300]
    return text


def _capped_run(args: list[str], limit_bytes: int = 1536 << 20) -> subprocess.CompletedProcess[str]:
    """``reasonnav ARGS`` in a subprocess whose address space is capped (resource.setrlimit)."""
    code = textwrap.dedent(f"""
        import resource, sys
        resource.setrlimit(resource.RLIMIT_AS, ({limit_bytes}, {limit_bytes}))
        from reasonnav.cli import main
        sys.exit(main({args!r}))
    """)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


def test_alias_bomb_floor_plan_is_refused_under_a_memory_cap(tmp_path: Path) -> None:
    f = tmp_path / "bomb.yaml"
    f.write_text(BOMB)
    assert len(BOMB) < 2100
    res = _capped_run(["world", "validate", str(f)])
    assert res.returncode == 2, res.stderr[-1000:]
    text = res.stdout + res.stderr
    assert "aliases expand the document" in text and "Traceback" not in text
    assert len(text) < 800


def test_alias_bomb_suite_is_refused_under_a_memory_cap(tmp_path: Path) -> None:
    f = tmp_path / "suite.yaml"
    f.write_text(BOMB + "name: s\ntasks:\n  - {id: t, world: small, goal: *i}\n")
    res = _capped_run(["bench", "episodes", "--suite", str(f), "--out", str(tmp_path / "o")])
    assert res.returncode == 2, res.stderr[-1000:]
    text = res.stdout + res.stderr
    assert "aliases expand the document" in text and "Traceback" not in text
    assert len(text) < 800
    assert not (tmp_path / "o").exists()


def test_deep_nesting_is_an_error_not_a_recursion_error(tmp_path: Path) -> None:
    for name, text in (("deep.yaml", "[" * 100_000 + "]" * 100_000), ("deep.json", "[" * 100_000 + "]" * 100_000),
                       ("deepmap.yaml", "a: " + "{b: " * 5000 + "1" + "}" * 5000)):
        f = tmp_path / name
        f.write_text(text)
        assert "nesting deeper than" in _error(f)


def test_duplicate_keys_are_errors(tmp_path: Path) -> None:
    f = tmp_path / "dup.yaml"
    f.write_text(_read_text("small")[1] + "\nwall_height: 4.0\n")
    assert "duplicate key 'wall_height'" in _error(f)
    j = tmp_path / "dup.json"
    j.write_text('{"name": "a", "name": "b"}')
    assert "duplicate key 'name'" in _error(j)
    with pytest.raises(ValueError, match="duplicate key"):
        load_yaml_bounded("a: {x: 1, x: 2}")


def test_booleans_are_not_numbers(tmp_path: Path) -> None:
    def edit(d: dict[str, Any]) -> None:
        d["start"]["x"] = True
        d["floors"][0]["level"] = True

    text = _error(_plan(tmp_path, edit))
    assert "start.x" in text and "floors[0]" in text and "got True" in text


def test_a_door_narrower_than_the_robot_is_an_error(tmp_path: Path) -> None:
    def edit(d: dict[str, Any]) -> None:
        d["floors"][0]["rooms"][0]["door"]["width"] = 0.4

    text = _error(_plan(tmp_path, edit))
    assert "room 101" in text and "narrower than the robot" in text and str(MIN_DOOR_WIDTH) in text


def test_huge_labels_coordinates_and_files_hit_documented_limits(tmp_path: Path) -> None:
    def label(d: dict[str, Any]) -> None:
        d["floors"][0]["rooms"][0]["label"] = "x" * 200_000

    text = _error(_plan(tmp_path, label))
    assert f"at most {MAX_TEXT} characters" in text and len(text) < 600

    def far(d: dict[str, Any]) -> None:
        d["floors"][0]["corridors"][0]["rect"] = [0.0, 0.0, 1_000_000.0, 2.4]

    assert "less than or equal to 10000" in _error(_plan(tmp_path, far))

    def long(d: dict[str, Any]) -> None:
        d["floors"][0]["corridors"][0]["rect"] = [0.0, 0.0, 5000.0, 2.4]

    assert "more than the limit of" in _error(_plan(tmp_path, long))

    def nan(d: dict[str, Any]) -> None:
        d["start"]["y"] = float("nan")

    assert "start.y" in _error(_plan(tmp_path, nan, "p.json"))
    big = tmp_path / "big.yaml"
    big.write_text("#" * (MAX_FILE_BYTES + 1))
    assert "more than the limit" in _error(big)


def test_many_problems_are_listed_boundedly(tmp_path: Path) -> None:
    def many(d: dict[str, Any]) -> None:
        npc = d["floors"][0]["npcs"][0]
        d["floors"][0]["npcs"] = [{**npc, "id": f"n{i}", "pos": [500.0, 500.0]} for i in range(1000)]

    text = _error(_plan(tmp_path, many))
    assert "1000 problems" in text and "... and 970 more" in text


def test_a_start_inside_a_person_is_an_error(tmp_path: Path) -> None:
    def edit(d: dict[str, Any]) -> None:
        npc = d["floors"][0]["npcs"][0]
        d["start"].update(x=npc["pos"][0] + 0.04, y=npc["pos"][1])

    assert "would start inside them" in _error(_plan(tmp_path, edit))


def test_generated_seed_3_starts_clear_of_people(tmp_path: Path) -> None:
    import math

    from reasonnav.sim.floorplan import START_NPC_CLEARANCE
    from reasonnav.sim.generator import generate

    for seed in (3, 11, 14, 42):  # each once put an NPC within 0.6 m of the start
        plan = generate(seed=seed, rooms=40)
        s = plan.start
        near = min(math.dist(n.pos, (s.x, s.y)) for n in plan.floor(s.floor).npcs)
        assert near >= START_NPC_CLEARANCE, (seed, near)
