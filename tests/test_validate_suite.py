"""Suite checks (sim/validate.py check_suite): world, start pose, goal, time limit; bench refuses bad suites."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from reasonnav.cli import main
from reasonnav.evaluation import list_suites, load_suite
from reasonnav.evaluation import main as bench_main
from reasonnav.sim.validate import check_suite

WORLDS = Path(__file__).resolve().parents[1] / "sim" / "worlds"


def _suite(tmp_path: Path, tasks: list[dict[str, object]]) -> Path:
    path = tmp_path / "suite.yaml"
    path.write_text(yaml.safe_dump({"name": "t", "tasks": tasks}, sort_keys=False), encoding="utf-8")
    return path


@pytest.mark.parametrize("name", [pytest.param(s, marks=pytest.mark.slow) if s == "styles" else s
                                  for s in list_suites()])
def test_shipped_suites_validate(name: str) -> None:
    problems = check_suite(load_suite(name))
    assert [f.line() for f in problems if f.severity == "error"] == []


def test_each_task_problem_is_found(tmp_path: Path) -> None:
    path = _suite(tmp_path, [
        {"id": "ok", "world": "small", "goal": "104"},
        {"id": "no-world", "world": "atlantis", "goal": "104"},
        {"id": "wall", "world": "small", "goal": "104", "start": {"floor": 1, "x": 1.0, "y": 0.27, "yaw": 0}},
        {"id": "person", "world": "small", "goal": "104", "start": {"floor": 1, "x": 8.9, "y": 1.2, "yaw": 0}},
        {"id": "no-room", "world": "small", "goal": "999"},
        {"id": "nobody", "world": "small", "goal": "Dr. Nobody"},
        {"id": "short", "world": "small", "goal": "104", "time_limit": 2},
        {"id": "upstairs", "world": "two_floor", "goal": "204"},
    ])
    problems = check_suite(load_suite(path))
    for f in problems:
        print(f.line())
    by_task: dict[str, list[str]] = {}
    for f in problems:
        if f.element.startswith("tasks["):
            by_task.setdefault(f.element.split("(")[1].split(")")[0], []).append(f.problem)
    assert set(by_task) == {"no-world", "wall", "person", "no-room", "nobody", "short"}
    assert any("atlantis" in p or "built-in world" in p for p in by_task["no-world"])
    assert any("robot's radius" in p for p in by_task["wall"])
    assert any("inside the person" in p for p in by_task["person"])
    assert any("999" in p for p in by_task["no-room"])
    assert any("Dr. Nobody" in p for p in by_task["nobody"])
    assert any("straight-line time" in p for p in by_task["short"])


def test_goal_unreachable_by_the_robot(tmp_path: Path) -> None:
    data = yaml.safe_load((WORLDS / "small.yaml").read_text(encoding="utf-8"))
    data["floors"][0]["corridors"] = [
        {"id": "W", "rect": [0.0, 0.0, 5.8, 2.4]},
        {"id": "neck", "rect": [5.7, 1.0, 6.4, 1.4]},  # 0.4 m: the robot (0.6 m) cannot pass
        {"id": "E", "rect": [6.3, 0.0, 12.0, 2.4]},
    ]
    data["floors"][0]["signs"] = []
    data["floors"][0]["posters"] = []
    (tmp_path / "necked.yaml").write_text(yaml.safe_dump(data), encoding="utf-8")
    path = _suite(tmp_path, [{"id": "far", "world": "necked.yaml", "goal": "104"}])
    problems = check_suite(load_suite(path))
    assert any("world necked.yaml" in f.element and "room 104" in f.element for f in problems)
    assert any(f.element.startswith("tasks[0] (far).world") for f in problems)


def test_suite_validate_command_and_bench_refuse_before_running(tmp_path: Path,
                                                                capsys: pytest.CaptureFixture[str]) -> None:
    bad = _suite(tmp_path, [{"id": "no-room", "world": "small", "goal": "999"}])
    assert main(["suite", "validate", str(bad)]) == 2
    assert "INVALID" in capsys.readouterr().err
    out = tmp_path / "bench"
    assert main(["bench", "episodes", "--suite", str(bad), "--ablations", "full", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "999" in err and "nothing was run" in err
    assert not (out / "full").exists()
    assert main(["suite", "validate", "hospital"]) == 0
    with pytest.raises(Exception, match="nothing was run"):
        bench_main(["--suite", str(bad), "--ablations", "full", "--out", str(out)])
