"""The suites' time-limit rule: 900 s per 100 m of shortest path, never less (docs/benchmark.md)."""

from __future__ import annotations

import pytest

from reasonnav.evaluation import (
    PAPER_TIME_LIMIT,
    EpisodeRecord,
    load_suite,
    scaled_time_limit,
    summarise,
)


@pytest.mark.parametrize(("shortest", "expected"), [
    (None, 900.0),  # unknown shortest path: the base limit
    (35.0, 900.0),
    (100.0, 900.0),
    (114.1, 1026.9),
    (305.7, 2751.3),
])
def test_limit_grows_with_the_shortest_path_beyond_the_scale(shortest, expected):
    assert scaled_time_limit(900.0, shortest, 100.0) == pytest.approx(expected)


def test_no_rule_keeps_the_task_limit():
    assert scaled_time_limit(900.0, 500.0, None) == 900.0
    assert scaled_time_limit(600.0, 50.0, 100.0) == 600.0


def test_generated_suites_carry_the_rule_and_the_hospital_does_not():
    for name in ("styles", "generated", "multifloor", "nosigns"):
        assert load_suite(name).time_limit_scale_m == 100.0, name
    assert load_suite("hospital").time_limit_scale_m is None


def test_suite_file_rule_is_checked(tmp_path):
    from reasonnav.evaluation import SuiteError

    bad = tmp_path / "s.yaml"
    bad.write_text("name: s\ntime_limit_scale_m: -3\ntasks:\n  - {id: a, world: hospital, goal: '3027'}\n")
    with pytest.raises(SuiteError, match="time_limit_scale_m"):
        load_suite(bad)


def _rec(task: str, success: bool, duration: float, limit: float) -> EpisodeRecord:
    return EpisodeRecord(suite="s", task=task, ablation="full", backend="offline", success=success,
                         duration=duration, distance=50.0, shortest=40.0, decisions=1, vlm_calls=1, tokens=0,
                         cost=0.0, failure_reason="", causes=[], wall_time=1.0, latency_model="modelled",
                         log_path="", time_limit=limit)


def test_tables_say_how_many_succeeded_within_900_s():
    rows = summarise([_rec("a", True, 300.0, 900.0), _rec("b", True, 1500.0, 2700.0),
                      _rec("c", False, 2700.0, 2700.0), _rec("d", False, 900.0, 900.0)])
    row = rows[0]
    assert row["success_rate"] == 50.0
    assert row["success_900_rate"] == 25.0  # b succeeded only after 900 s
    assert row["scaled_limits"] == 2
    assert PAPER_TIME_LIMIT == 900.0
