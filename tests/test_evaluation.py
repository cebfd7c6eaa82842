"""Evaluation: suites, metrics with the paper's failure penalties, SPL, failure table, resumability."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import pytest

from reasonnav.evaluation import (
    FAIL_DISTANCE,
    FAIL_DURATION,
    EpisodeRecord,
    SuiteError,
    Task,
    _mentions_target,
    failure_table,
    list_suites,
    load_suite,
    markdown_table,
    resolve_goal,
    run_suite,
    summarise,
)


def _rec(task: str, ablation: str, success: bool, duration: float, distance: float, shortest: float | None = 10.0,
         causes: list[str] | None = None) -> EpisodeRecord:
    return EpisodeRecord(
        suite="s", task=task, ablation=ablation, backend="offline", success=success, duration=duration,
        distance=distance, shortest=shortest, decisions=5, vlm_calls=7, tokens=0, cost=0.0,
        failure_reason="" if success else "timeout", causes=causes or [], wall_time=1.0, latency_model="modelled",
        log_path="",
    )


def test_builtin_suites_load() -> None:
    names = list_suites()
    assert {"hospital", "generated", "multifloor", "nosigns"} <= set(names)
    hospital = load_suite("hospital")
    assert len(hospital.tasks) == 14
    assert len({(t.goal, tuple(sorted((t.start or {}).items()))) for t in hospital.tasks}) == 14


def test_bad_suites_give_clear_errors(tmp_path: Path) -> None:
    with pytest.raises(SuiteError, match="unknown suite"):
        load_suite("no-such-suite")
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\ntasks:\n  - {id: a, world: small}\n")
    with pytest.raises(SuiteError, match=r"tasks\[0\]: missing 'goal'"):
        load_suite(bad)
    bad.write_text("name: x\ntasks:\n  - {id: a, world: small, goal: '101', colour: red}\n")
    with pytest.raises(SuiteError, match="unknown key"):
        load_suite(bad)
    bad.write_text("name: x\ntasks:\n  - {id: a, world: small, goal: '101'}\n  - {id: a, world: small, goal: '102'}\n")
    with pytest.raises(SuiteError, match="duplicate id"):
        load_suite(bad)


def test_summary_counts_failures_as_paper_penalties() -> None:
    recs = [_rec("a", "full", True, 100.0, 20.0, shortest=10.0), _rec("b", "full", False, 333.0, 44.0)]
    (row,) = summarise(recs)
    assert row["success_rate"] == 50.0
    assert row["avg_duration_s"] == pytest.approx((100.0 + FAIL_DURATION) / 2)
    assert row["avg_distance_m"] == pytest.approx((20.0 + FAIL_DISTANCE) / 2)
    # SPL: success weighted by shortest / max(actual, shortest); failures count 0.
    assert row["spl"] == pytest.approx((10.0 / 20.0 + 0.0) / 2)


def test_skill_recoveries_are_counted_by_kind_in_the_summary_and_the_table() -> None:
    a = _rec("a", "full", True, 100.0, 20.0)
    a.recoveries = {"Press call (recovery)": 1, "approach moved": 2}
    b = _rec("b", "full", True, 100.0, 20.0)
    b.recoveries = {"approach moved": 1}
    (row,) = summarise([a, b, _rec("c", "full", True, 100.0, 20.0)])
    assert row["recoveries"] == 4
    assert row["recoveries_text"] == "4 in 2 episodes (Press call (recovery) 1, approach moved 3)"
    (none,) = summarise([_rec("c", "full", True, 100.0, 20.0)])
    assert none["recoveries"] == 0 and none["recoveries_text"] == "0"
    from reasonnav.evaluation import MAIN_COLUMNS

    md = markdown_table([row], MAIN_COLUMNS)
    assert "Skill recoveries" in md and "Press call (recovery) 1" in md
    # result.json keeps them; an older result.json without the field still loads.
    assert asdict(a)["recoveries"] == {"Press call (recovery)": 1, "approach moved": 2}
    old = {k: v for k, v in asdict(b).items() if k != "recoveries"}
    assert EpisodeRecord(**old).recoveries == {}


def test_failure_table_percentages() -> None:
    recs = [
        _rec("a", "full", False, 900, 100, causes=["timeout", "detection missed"]),
        _rec("b", "full", False, 900, 100, causes=["timeout", "reasoning failure"]),
        _rec("c", "full", True, 50, 10),
    ]
    table = {r["cause"]: r for r in failure_table(recs)}
    assert table["timeout"]["count"] == 2
    assert table["timeout"]["percentage"] == pytest.approx(50.0)
    assert table["detection missed"]["percentage"] == pytest.approx(25.0)
    md = markdown_table(list(table.values()), [("cause", "Cause", ""), ("percentage", "%", ".1f")])
    assert "| timeout | 50.0 |" in md


def test_mentions_target_ranges() -> None:
    assert _mentions_target("{'North': ['Room 3026-3040']}", "3027")
    assert not _mentions_target("{'North': ['Room 3001-3012']}", "3027")
    assert _mentions_target("go to B210-B230", "B214")


def test_resolve_auto_goals() -> None:
    far = resolve_goal("auto-far", "small")
    mid = resolve_goal("auto-mid", "small")
    assert far != mid
    assert resolve_goal("3027", "hospital") == "3027"
    with pytest.raises(SuiteError):
        resolve_goal("auto-nonsense", "small")


def test_run_suite_resumes_finished_episodes(tmp_path: Path) -> None:
    # A finished episode's result.json with a matching fingerprint is reused and not run again (no
    # simulator is started here).
    from reasonnav.evaluation import episode_fingerprint

    out = tmp_path / "bench"
    suite_file = tmp_path / "s.yaml"
    suite_file.write_text("name: s\ntasks:\n  - {id: t1, world: small, goal: '101'}\n")
    suite = load_suite(suite_file)
    rec = _rec("t1", "full", True, 12.0, 3.0)
    rec.fingerprint = episode_fingerprint(suite.tasks[0], "full", "offline", "small")
    (out / "full" / "t1").mkdir(parents=True)
    (out / "full" / "t1" / "result.json").write_text(json.dumps(asdict(rec)))
    records = run_suite(suite, ["full"], out_dir=out, progress=False)
    assert records == [rec]


def test_vlm_only_ablations_need_a_vlm(tmp_path: Path) -> None:
    suite_file = tmp_path / "s.yaml"
    suite_file.write_text("name: s\ntasks:\n  - {id: t1, world: small, goal: '101'}\n")
    with pytest.raises(SuiteError, match="--backend openai"):
        run_suite(load_suite(suite_file), ["no-map-image"], out_dir=tmp_path / "o", progress=False)
    with pytest.raises(SuiteError, match="unknown ablation"):
        run_suite(load_suite(suite_file), ["bogus"], out_dir=tmp_path / "o", progress=False)


def test_task_defaults() -> None:
    t = Task(id="x", world="small", goal="101")
    assert t.time_limit == 900.0 and t.start is None


def test_small_suite_end_to_end(tmp_path: Path) -> None:
    # Two real episodes in the small pybullet world: one success, one that runs out of time (3 s), and
    # a task that is refused before it starts (no room 999); then the tables, failure causes, outputs.
    from reasonnav.evaluation import write_outputs

    suite_file = tmp_path / "s.yaml"
    suite_file.write_text(
        "name: s\ntasks:\n"
        "  - {id: ok, world: small, goal: '104'}\n"
        "  - {id: nope, world: small, goal: '104', time_limit: 3}\n"
        "  - {id: impossible, world: small, goal: '999'}\n"
    )
    out = tmp_path / "bench"
    records = run_suite(load_suite(suite_file), ["full"], out_dir=out, progress=False)
    by_id = {r.task: r for r in records}
    assert by_id["ok"].success and by_id["ok"].shortest and by_id["ok"].shortest > 1.0
    assert by_id["ok"].distance >= by_id["ok"].shortest * 0.8
    assert not by_id["nope"].success
    assert "timeout" in by_id["nope"].causes
    assert not by_id["impossible"].success and "not in floor plan" in by_id["impossible"].failure_reason
    assert not (out / "full" / "impossible" / "result.json").exists()  # retried on a rerun
    (row,) = summarise(records)
    assert row["success_rate"] == pytest.approx(100.0 / 3)
    paths = write_outputs(records, out, plots=True)
    assert "Success Rate" in paths["markdown"].read_text()
    assert paths["success_png"].exists()
    assert (out / "full" / "ok" / "result.json").exists()
    saved = json.loads((out / "full" / "ok" / "result.json").read_text())
    assert isinstance(saved["recoveries"], dict)  # skill retries, by subtree (empty when none ran)
    assert "Skill recoveries" in paths["markdown"].read_text()


def test_ray_executor_runs_episodes_on_a_local_ray_instance(tmp_path: Path) -> None:
    ray = pytest.importorskip("ray", reason="the Ray path needs the optional extra reasonnav[ray]")
    suite_file = tmp_path / "s.yaml"
    suite_file.write_text("name: s\ntasks:\n  - {id: near, world: small, goal: '101', time_limit: 120}\n")
    try:
        records = run_suite(load_suite(suite_file), ["full"], out_dir=tmp_path / "bench", workers=1,
                            executor="ray", progress=False)
    finally:
        ray.shutdown()
    (rec,) = records
    assert rec.task == "near" and rec.success
    assert (tmp_path / "bench" / "full" / "near" / "result.json").exists()


def test_an_episode_that_cannot_start_is_a_recorded_failure_and_the_suite_goes_on(tmp_path: Path) -> None:
    suite_file = tmp_path / "s.yaml"
    suite_file.write_text(
        "name: s\ntasks:\n  - {id: wall, world: small, goal: '101', start: {floor: 1, x: -3.0, y: -3.0, yaw: 0}}\n"
    )
    out = tmp_path / "bench"
    (rec,) = run_suite(load_suite(suite_file), ["full"], out_dir=out, progress=False)
    assert not rec.success and rec.failure_reason.startswith("error: StartPoseError")
    assert "start (-3.0, -3.0)" in rec.failure_reason and rec.causes == ["error"]
    assert (out / "full" / "wall" / "error.txt").exists()
    assert not (out / "full" / "wall" / "result.json").exists()  # a rerun tries it again
    rows = failure_table([rec])
    assert rows[-1] == {"cause": "error", "count": 1, "percentage": 100.0}


def test_hospital_tasks_start_on_free_floor() -> None:
    # Every task starts where the robot fits: not in a wall, not in a person.
    from reasonnav.sim.floorplan import Start, load_floorplan
    from reasonnav.sim.robot import SimConfig, SimRobot

    tasks = [t for t in load_suite("hospital").tasks if t.start]
    assert len(tasks) == 14
    for world in {t.world for t in tasks}:
        plan = load_floorplan(world)
        robot = SimRobot(plan, SimConfig(camera_rate=0.0))
        try:
            for t in tasks:
                if t.world != world:
                    continue
                s = Start(**t.start)
                robot._level = s.floor
                robot.world.set_active_level(s.floor)
                state = robot._truth.copy()
                state[:2] = (s.x, s.y)
                assert robot.world.is_free(s.x, s.y, s.floor, clearance=0.15), f"{t.id}: start in a wall"
                assert robot._penetration(state) >= -0.01, f"{t.id}: start ({s.x}, {s.y}) collides with the world"
        finally:
            robot.close()


def test_cpu_summary_sums_episode_cpu_and_says_what_it_is_on_two_cores() -> None:
    from reasonnav.evaluation import cpu_summary

    a, b, c = _rec("t1", "full", True, 300.0, 10.0), _rec("t2", "full", False, 900.0, 10.0), _rec("t3", "full", True,
                                                                                                  100.0, 1.0)
    a.cpu_time, b.cpu_time = 30.0, 90.0  # c kept from a run that did not time its CPU
    line = cpu_summary([a, b, c], wall=600.0, workers=2)
    assert "CPU: 120 s over 2 of 3 episodes, 10.00 sim s per CPU s" in line
    assert "1.0 min on 2 cores fully used" in line and "10.0 min of wall on 2 worker(s)" in line
