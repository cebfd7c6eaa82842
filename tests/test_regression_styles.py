"""Slow regression: three hospital tasks and one task per building style, full system, must succeed.

A reasoner change that breaks any of them cannot land unnoticed. Run with
``python -m pytest -m slow tests/test_regression_styles.py`` (about 1-2 CPU minutes per episode).
The style tasks are from the development split of the ``styles`` suite (seeds 1001-1026), never
from the held-out report split.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import pytest

from reasonnav.evaluation import Task, load_suite, resolve_goal, resolve_world, run_one

HOSPITAL = ["h01", "h05", "h07"]
# One development task per style (reasonnav/suites/styles.yaml; the comment there names its style).
STYLE_TASKS = {
    "letters": "d02",
    "dashed": "d03",
    "blocks": "d05",
    "dotted": "d07",
    "suffix": "d09",
    "rooms": "d11",
    "descending": "d13",
    "oddeven": "d15",
    "uwings": "d17",
    "nosigns": "d19",
    "lobby": "d21",
    "partial": "d23",
    "departments": "d25",
}


def _run(suite_name: str, task_id: str, tmp_path: Path):
    suite = load_suite(suite_name)
    (task,) = [t for t in suite.tasks if t.id == task_id]
    world = resolve_world(task.world, suite.base_dir, tmp_path / "worlds")
    task = Task(**{**asdict(task), "goal": resolve_goal(task.goal, world, task.start)})
    return run_one(task, "full", "offline", tmp_path, suite.name, world)


def test_style_tasks_cover_every_style():
    from reasonnav.sim.generator import STYLES

    suite = load_suite("styles")
    by_id = {t.id: t for t in suite.tasks}
    assert set(STYLE_TASKS) == set(STYLES) - {"classic"}
    for style, task_id in STYLE_TASKS.items():
        assert f"style={style}" in by_id[task_id].world
        assert 1001 <= int(by_id[task_id].world.split("seed=")[1].split(",")[0]) <= 1026


@pytest.mark.slow
@pytest.mark.parametrize("task_id", HOSPITAL)
def test_hospital_task_succeeds(task_id: str, tmp_path: Path):
    rec = _run("hospital", task_id, tmp_path)
    assert rec.success, (rec.failure_reason, rec.causes)


@pytest.mark.slow
@pytest.mark.parametrize(("style", "task_id"), sorted(STYLE_TASKS.items()))
def test_style_task_succeeds(style: str, task_id: str, tmp_path: Path):
    rec = _run("styles", task_id, tmp_path)
    assert rec.success, (style, rec.failure_reason, rec.causes)
