"""``reasonnav report``: an episode's HTML page, the suite page, and both loaded in headless Chromium."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from reasonnav.episode import EpisodeConfig, run_episode
from reasonnav.evaluation import EpisodeRecord
from reasonnav.report import (
    ReportError,
    _TrueDistance,
    analyse,
    browser_check,
    find_chromium,
    write_report,
    write_suite_report,
)


def _need_chromium() -> None:
    # `make test` installs Debian's chromium (the Makefile's browser target); CI must have it.
    if find_chromium() is None and not os.environ.get("CI"):
        pytest.skip("chromium is not installed (make browser)")


@pytest.fixture(scope="module")
def failed_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("report") / "ep"
    res = run_episode(EpisodeConfig(world="hospital", goal="3027", time_limit=25.0, out_dir=out, record="bag",
                                    progress=False))
    assert not res.success and res.failure_reason == "timeout"
    return out


def test_page_of_a_real_episode_shows_map_decisions_reads_and_cause(failed_run: Path) -> None:
    page = write_report(failed_run)
    text = page.read_text()
    log = [json.loads(line) for line in (failed_run / "episode.jsonl").read_text().splitlines()]
    decisions = [r for r in log if r["kind"] == "decision"]
    assert decisions
    assert "FAILURE" in text and "timeout" in text
    assert "src='map_final.png'" in text and "<svg" in text
    for d in decisions:
        assert f"id='decision-{d['n']}'" in text and d["landmark"] in text
        assert f"src='decisions/decision_{d['n']:03d}.png'" in text
    assert "offline" in text  # the decision's source
    assert "href='bag/'" in text  # the recording is linked
    assert "robot 7" in text or "true path to goal" in text  # decisions were judged against the plan
    assert "Do you know where Room 3027 is?" in text  # the dialogue


def _judged_log(tmp_path: Path) -> Path:
    """A log whose decision 1 leads away from the goal (positions picked on the true plan's distance field)."""
    import numpy as np

    judge = _TrueDistance("hospital", "3027")
    start = (2.5, 1.2)
    d0 = judge(*start)
    assert d0 is not None
    h, w = judge.mask.shape
    free = np.flatnonzero(judge.mask.ravel() & np.isfinite(judge.dist))
    dist = judge.dist[free]
    toward = free[np.argmin(np.abs(dist - (d0 - 15)))]
    away = free[np.argmin(np.abs(dist - (d0 + 20)))]

    def xy(cell: int) -> list[float]:
        r, c = divmod(int(cell), w)
        return [judge.origin[0] + (c + 0.5) * judge.res, judge.origin[1] + (r + 0.5) * judge.res, 0.0]

    recs = [
        {"t": 0.0, "kind": "episode_start", "world": "hospital", "goal": "3027", "goal_room": "3027", "backend":
         "offline", "ablation": "full", "seed": 0, "floor": 3, "start": {"x": 2.5, "y": 1.2, "yaw": 0.0}},
        {"t": 1.0, "kind": "pose", "x": 2.5, "y": 1.2, "yaw": 0.0, "floor": 3, "truth": [2.5, 1.2]},
        {"t": 2.0, "kind": "decision", "n": 0, "index": 0, "landmark": "frontier_a", "category": "frontier",
         "position": xy(toward), "reasoning": "east along the corridor", "backend": "offline", "image": None},
        {"t": 3.0, "kind": "attach", "landmark": "sign_0", "rows": {}, "directions": {"East": ["3025-3041 Exam"]}},
        {"t": 4.0, "kind": "skill", "skill": "frontier", "landmark": "frontier_a", "success": True, "reason": ""},
        {"t": 5.0, "kind": "recovery", "leaf": "ChooseLandmark", "problem": "backend error: timeout",
         "used": "closest"},
        {"t": 5.5, "kind": "approach_moved", "leaf": "Approach door", "landmark": "door_9",
         "planned": {"x": 9.9, "y": 1.2, "yaw": 3.14}, "goal": {"x": 8.6, "y": 1.2, "yaw": 3.14},
         "reason": "the stand-off pose is not in free space the robot has seen, or a wall is between"},
        {"t": 5.8, "kind": "retry", "subtree": "Press call (recovery)", "failed": "Press call",
         "recovery": "Step up to the call panel", "attempt": 2, "retries": 1},
        {"t": 6.0, "kind": "decision", "n": 1, "index": 3, "landmark": "door_9", "category": "door",
         "position": xy(away), "reasoning": "closest landmark", "backend": "closest", "image": None,
         "source": "fallback:closest", "error": "timeout"},
        {"t": 9.0, "kind": "episode_end", "success": False, "failure_reason": "timeout", "duration": 9.0,
         "distance": 3.0, "decisions": 2, "vlm_calls": 2},
    ]
    run = tmp_path / "judged"
    run.mkdir()
    (run / "episode.jsonl").write_text("".join(json.dumps(r) + "\n" for r in recs))
    return run


def test_first_wrong_decision_is_named_and_linked(tmp_path: Path) -> None:
    run = _judged_log(tmp_path)
    views, note = analyse([json.loads(x) for x in (run / "episode.jsonl").read_text().splitlines()])
    assert note == ""
    assert views[0].flags == [] and views[0].d_choice < views[0].d_robot
    assert views[0].source == "offline"  # a log from before decisions carried their source
    assert views[1].source == "fallback (closest: timeout)" and views[1].recoveries
    assert views[1].flags[0].startswith("leads away from the goal")
    text = write_report(run).read_text()
    assert "First wrong decision: <a href='#decision-1'>decision 1</a>" in text
    assert "sign rows: East: 3025-3041 Exam" in text
    assert "1 approach pose(s) moved to seen free space" in text
    assert "approach_moved" in text and "not in free space the robot has seen" in text
    assert "2 recovery records" in text  # the decision's fallback and the skill's retry
    assert "Press call failed → Step up to the call panel" in text


def test_report_command_errors_are_one_line(tmp_path: Path) -> None:
    with pytest.raises(ReportError, match="no episode.jsonl"):
        write_report(tmp_path)
    cli = subprocess.run([sys.executable, "-m", "reasonnav.cli", "report", str(tmp_path / "nope")],
                         capture_output=True, text=True, timeout=60)
    assert cli.returncode == 2 and cli.stderr.count("\n") == 1 and "no such folder" in cli.stderr


def test_suite_page_links_one_page_per_episode(failed_run: Path, tmp_path: Path) -> None:
    rec = EpisodeRecord(suite="hospital", task="h01", ablation="full", backend="offline", success=False,
                        duration=25.0, distance=3.0, shortest=60.0, decisions=1, vlm_calls=1, tokens=0, cost=0.0,
                        failure_reason="timeout", causes=["timeout"], wall_time=9.0, latency_model="modelled",
                        log_path=str(failed_run / "episode.jsonl"))
    page = write_suite_report([rec], tmp_path)
    text = page.read_text()
    assert "Navigation results" in text and "Failure causes" in text and "h01" in text
    link = os.path.relpath(failed_run / "report.html", tmp_path)
    assert f"href='{link}'" in text and (failed_run / "report.html").is_file()


def test_pages_load_in_headless_chromium_without_errors(failed_run: Path, tmp_path: Path) -> None:
    _need_chromium()
    page = write_report(failed_run)
    res = browser_check(page, screenshot=tmp_path / "shot.png")
    print(res)
    assert res["console_errors"] == [] and res["broken_images"] == []
    n_decisions = sum(1 for line in (failed_run / "episode.jsonl").read_text().splitlines()
                      if json.loads(line)["kind"] == "decision")
    assert len(res["images"]) == 1 + n_decisions  # the final map and each decision's picture
    assert res["figures"] == 2 + n_decisions  # ... and the SVG path plot
    assert res["text_length"] > 500
    assert (tmp_path / "shot.png").read_bytes()[:4] == b"\x89PNG"


def test_browser_check_reports_a_broken_page(tmp_path: Path) -> None:
    """The check can fail: a missing picture and a script error are reported."""
    _need_chromium()
    page = tmp_path / "broken.html"
    page.write_text("<!DOCTYPE html><html><body><figure><img src='missing.png'></figure>"
                    "<script>console.error('boom')</script></body></html>")
    res = browser_check(page)
    assert res["broken_images"] == ["missing.png"]
    assert any("boom" in e for e in res["console_errors"])
    assert any("missing.png" in e for e in res["console_errors"])
    assert res["figures"] == 0


@pytest.mark.slow
def test_bench_episodes_keep_failed_bags_and_link_pages(tmp_path: Path) -> None:
    """The bench hook: a failed episode keeps its bag, a successful one does not; index.html links both pages."""
    from reasonnav.evaluation import load_suite, run_suite, write_outputs

    suite_file = tmp_path / "s.yaml"
    suite_file.write_text("name: s\ntasks:\n  - {id: ok, world: small, goal: '104'}\n"
                          "  - {id: short, world: small, goal: '104', time_limit: 3}\n")
    out = tmp_path / "bench"
    records = {r.task: r for r in run_suite(load_suite(suite_file), ["full"], out_dir=out, progress=False)}
    assert records["ok"].success and not records["short"].success
    ok_dir, short_dir = Path(records["ok"].log_path).parent, Path(records["short"].log_path).parent
    assert (short_dir / "bag" / "bag.mcap").is_file() and not (ok_dir / "bag").exists()
    paths = write_outputs(list(records.values()), out, plots=False)
    index = paths["html"].read_text()
    for d in (ok_dir, short_dir):
        assert f"href='{os.path.relpath(d / 'report.html', out)}'" in index and (d / "report.html").is_file()
    assert f"href='{os.path.relpath(short_dir / 'bag', out)}/'" in index
    if find_chromium() is not None or os.environ.get("CI"):
        res = browser_check(paths["html"])
        assert res["console_errors"] == [] and res["broken_images"] == []
