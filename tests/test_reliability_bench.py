"""The benchmark runner under faults: killed workers, a killed parent, corrupt and stale results,
concurrent runs into one --out, path-traversal task ids, unknown --tasks ids, an unreachable Ray.

The kill tests run ``python -m reasonnav.evaluation`` in a subprocess on the small pybullet world
(short time limits) and kill its processes with SIGKILL; the rest run no simulator (their tasks are
refused before an episode starts, or their results are reused).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import asdict
from pathlib import Path

import pytest

from reasonnav.errors import OutputLockedError, TaskIdError
from reasonnav.evaluation import (
    EpisodeRecord,
    OutLock,
    SuiteError,
    _next_attempt_dir,
    check_task_id,
    episode_fingerprint,
    load_suite,
    run_suite,
)


def _rec(task: str, fingerprint: dict[str, str] | None = None) -> EpisodeRecord:
    return EpisodeRecord(
        suite="s", task=task, ablation="full", backend="offline", success=True, duration=12.0, distance=3.0,
        shortest=2.5, decisions=1, vlm_calls=1, tokens=0, cost=0.0, failure_reason="", causes=[], wall_time=1.0,
        latency_model="modelled", log_path="", fingerprint=fingerprint or {},
    )


def _suite(tmp_path: Path, body: str) -> Path:
    f = tmp_path / "s.yaml"
    f.write_text("name: s\ntasks:\n" + body)
    return f


def _children(pid: int) -> list[int]:
    """Pids whose parent is ``pid`` (from /proc)."""
    out = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(d))
    return out


def _cmdline(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return f.read().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _episode_workers(pid: int, n: int, wall: float = 90.0) -> list[int]:
    t0 = time.monotonic()
    while time.monotonic() - t0 < wall:
        kids = [c for c in _children(pid) if "spawn_main" in _cmdline(c)]
        if len(kids) >= n:
            return kids
        time.sleep(0.2)
    raise AssertionError(f"{n} episode workers did not start under pid {pid}")


def _bench(args: list[str], **kw: object) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "reasonnav.evaluation", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, **kw)  # type: ignore[call-overload]


def test_a_killed_worker_is_a_failed_episode_and_the_suite_goes_on(tmp_path: Path) -> None:
    suite = _suite(tmp_path, "  - {id: a, world: small, goal: '104', time_limit: 15}\n"
                             "  - {id: b, world: small, goal: '103', time_limit: 15}\n")
    out = tmp_path / "bench"
    args = ["--suite", str(suite), "--ablations", "full", "--workers", "2", "--out", str(out), "--no-plots"]
    proc = _bench(args)
    try:
        victim = _episode_workers(proc.pid, 2)[0]
        os.kill(victim, signal.SIGKILL)
        text, _ = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    print(text[-3000:])
    assert proc.returncode == 0, text[-2000:]
    assert "Traceback" not in text and "BrokenProcessPool" not in text
    assert (out / "tables.md").exists() and (out / "episodes.jsonl").exists()
    rows = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    died = [r for r in rows if "worker died" in r["failure_reason"]]
    assert len(rows) == 2 and len(died) == 1, rows
    assert "SIGKILL" in died[0]["failure_reason"] and died[0]["causes"] == ["error"]
    dead, other = died[0]["task"], ({"a", "b"} - {died[0]["task"]}).pop()
    assert (out / "full" / other / "result.json").exists()
    assert not (out / "full" / dead / "result.json").exists()
    assert "worker died" in (out / "full" / dead / "error.txt").read_text()
    # The rerun retries the dead one only and says so.
    again = _bench(args)
    text2, _ = again.communicate(timeout=600)
    print(text2[-2000:])
    assert again.returncode == 0
    assert "1 errored before" in text2
    assert "1 finished episode(s) reused" in text2 or "changed code" in text2  # code edited meanwhile
    assert (out / "full" / dead / "result.json").exists()
    assert not (out / "full" / dead / "error.txt").exists()


def test_workers_die_with_a_killed_parent(tmp_path: Path) -> None:
    suite = _suite(tmp_path, "  - {id: a, world: small, goal: '104', time_limit: 300}\n"
                             "  - {id: b, world: small, goal: '103', time_limit: 300}\n")
    proc = _bench(["--suite", str(suite), "--ablations", "full", "--workers", "2", "--out", str(tmp_path / "o"),
                   "--no-plots"])
    try:
        workers = _episode_workers(proc.pid, 2)
        everyone = _children(proc.pid)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        t0 = time.monotonic()
        while any(_alive(p) for p in everyone) and time.monotonic() - t0 < 30:
            time.sleep(0.2)
        left = [(p, _cmdline(p)) for p in everyone if _alive(p)]
        assert not left, f"processes outlived the parent: {left}"
        assert set(workers) <= set(everyone)
    finally:
        for p in _children(proc.pid):
            os.kill(p, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        if proc.stdout is not None:
            proc.stdout.close()


def test_corrupt_results_are_set_aside_and_rerun(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    suite = load_suite(_suite(tmp_path, "  - {id: t1, world: small, goal: '999'}\n"
                                        "  - {id: t2, world: small, goal: '998'}\n"))
    out = tmp_path / "bench"
    for tid, text in (("t1", '{"suite": "s", "task": "t1", "abl'), ("t2", "")):  # truncated, empty
        (out / "full" / tid).mkdir(parents=True)
        (out / "full" / tid / "result.json").write_text(text)
    records = run_suite(suite, ["full"], out_dir=out, isolate=False)
    printed = capsys.readouterr().out
    assert "2 corrupt" in printed and "set aside unreadable" in printed
    assert len(records) == 2 and all(not r.success for r in records)  # rerun (the goals are impossible)
    for tid in ("t1", "t2"):
        assert not (out / "full" / tid / "result.json").exists()
        assert len(list((out / "full" / tid).glob("result.json.corrupt-*"))) == 1


def test_stale_results_are_rerun_with_the_reason(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import shutil

    from reasonnav.sim.floorplan import _read_text

    world = tmp_path / "w.yaml"
    world.write_text(_read_text("small")[1])
    suite_file = _suite(tmp_path, "  - {id: t1, world: w.yaml, goal: '999', time_limit: 100}\n"
                                  "  - {id: t2, world: w.yaml, goal: '998'}\n"
                                  "  - {id: t3, world: w.yaml, goal: '997'}\n")
    suite = load_suite(suite_file)
    out = tmp_path / "bench"
    old_t1 = suite.tasks[0].__class__(**{**asdict(suite.tasks[0]), "time_limit": 50.0})  # the time limit changed
    (out / "full" / "t1").mkdir(parents=True)
    (out / "full" / "t1" / "result.json").write_text(
        json.dumps(asdict(_rec("t1", episode_fingerprint(old_t1, "full", "offline", str(world))))))
    (out / "full" / "t2").mkdir(parents=True)
    (out / "full" / "t2" / "result.json").write_text(
        json.dumps(asdict(_rec("t2", episode_fingerprint(suite.tasks[1], "full", "offline", str(world))))))
    (out / "full" / "t3").mkdir(parents=True)
    fp3 = episode_fingerprint(suite.tasks[2], "full", "offline", str(world), decision_latency=5.0)  # other backend
    (out / "full" / "t3" / "result.json").write_text(json.dumps(asdict(_rec("t3", fp3))))
    records = run_suite(suite, ["full"], out_dir=out, isolate=False)
    printed = capsys.readouterr().out
    by = {r.task: r for r in records}
    assert by["t2"].success and by["t2"].duration == 12.0  # unchanged: reused
    assert not by["t1"].success and not by["t3"].success  # rerun
    assert "1 finished episode(s) reused, 2 stale" in printed
    assert "changed task" in printed and "changed backend" in printed
    # The world file's content changes: every result is stale, for that reason.
    (out / "full" / "t2" / "result.json").write_text(
        json.dumps(asdict(_rec("t2", episode_fingerprint(suite.tasks[1], "full", "offline", str(world))))))
    with world.open("a") as f:
        f.write("\ndescription: edited\n")
    run_suite(suite, ["full"], out_dir=out, isolate=False)
    assert "changed world" in capsys.readouterr().out
    # A result written by older code (no fingerprint) is stale too.
    shutil.rmtree(out / "full" / "t2")
    (out / "full" / "t2").mkdir(parents=True)
    (out / "full" / "t2" / "result.json").write_text(json.dumps(asdict(_rec("t2"))))
    run_suite(suite, ["full"], out_dir=out, isolate=False)
    assert "changed no fingerprint" in capsys.readouterr().out


def test_one_run_per_out_folder(tmp_path: Path) -> None:
    suite_file = _suite(tmp_path, "  - {id: t1, world: small, goal: '999'}\n")
    out = tmp_path / "bench"
    with OutLock(out):
        with pytest.raises(OutputLockedError, match=f"pid {os.getpid()}"):
            run_suite(load_suite(suite_file), ["full"], out_dir=out, progress=False, isolate=False)
        possible = tmp_path / "p.yaml"
        possible.write_text("name: s\ntasks:\n  - {id: t1, world: small, goal: '104'}\n")
        cli = subprocess.run([sys.executable, "-m", "reasonnav.cli", "bench", "episodes", "--suite", str(possible),
                              "--ablations", "full", "--out", str(out)], capture_output=True, text=True, timeout=120)
        assert cli.returncode == 2, cli.stderr
        assert "another benchmark run" in cli.stderr and "Traceback" not in cli.stderr
    run_suite(load_suite(suite_file), ["full"], out_dir=out, progress=False, isolate=False)  # released


def test_each_attempt_gets_its_own_log_folder(tmp_path: Path) -> None:
    ep = tmp_path / "full" / "t1"
    assert _next_attempt_dir(ep).name == "attempt-1"
    assert _next_attempt_dir(ep).name == "attempt-2"
    (ep / "attempt-7").mkdir()
    assert _next_attempt_dir(ep).name == "attempt-8"


@pytest.mark.parametrize("bad", ["../../x", "/abs", "a/b", "..", "a\\b", "", ".hidden", "x" * 65, True])
def test_task_ids_are_plain_names(tmp_path: Path, bad: object) -> None:
    with pytest.raises(TaskIdError):
        check_task_id(bad)
    f = tmp_path / "s.yaml"
    f.write_text("name: s\ntasks:\n  - " + json.dumps({"id": bad, "world": "small", "goal": "101"}) + "\n")
    with pytest.raises(TaskIdError, match="not a plain name"):
        load_suite(f)
    assert check_task_id("h01-full.2") == "h01-full.2"


def test_unknown_tasks_ids_and_bad_fields_are_errors(tmp_path: Path) -> None:
    suite_file = _suite(tmp_path, "  - {id: t1, world: small, goal: '104'}\n")
    cli = subprocess.run([sys.executable, "-m", "reasonnav.cli", "bench", "episodes", "--suite", str(suite_file),
                          "--tasks", "t1,t9", "--out", str(tmp_path / "o")], capture_output=True, text=True,
                         timeout=120)
    assert cli.returncode == 2 and "'t9'" in cli.stderr and "Traceback" not in cli.stderr
    assert not (tmp_path / "o").exists()
    for field, value in (("time_limit", "abc"), ("time_limit", True), ("time_limit", -5), ("seed", 1.5),
                         ("start", {"x": "nan", "y": 1}), ("start", [1, 2]), ("world", ["x"] * 1000)):
        f = tmp_path / "bad.yaml"
        f.write_text("name: s\ntasks:\n  - " + json.dumps({"id": "t", "world": "small", "goal": "1", field: value}))
        with pytest.raises(SuiteError) as err:
            load_suite(f)
        assert len(str(err.value)) < 400, str(err.value)


def test_unreachable_ray_cluster_is_an_error_not_a_hang(tmp_path: Path) -> None:
    pytest.importorskip("ray", reason="the Ray path needs the optional extra reasonnav[ray]")
    suite_file = _suite(tmp_path, "  - {id: t1, world: small, goal: '104'}\n")
    cli = subprocess.run([sys.executable, "-m", "reasonnav.cli", "bench", "episodes", "--suite", str(suite_file),
                          "--ablations", "full", "--executor", "ray", "--address", "127.0.0.1:1", "--out",
                          str(tmp_path / "o")], capture_output=True, text=True, timeout=180)
    assert cli.returncode == 2, cli.stderr[-2000:]
    assert "cannot reach the Ray cluster" in cli.stderr and "Traceback" not in cli.stderr


def test_a_worker_runs_several_episodes_then_a_fresh_one_takes_over(tmp_path: Path) -> None:
    # Three episodes on one worker that runs two at most: the first two share a process (imports
    # and OCR models loaded once), the third gets a fresh one; every episode's log says which.
    suite = load_suite(_suite(tmp_path, "  - {id: a, world: small, goal: '104', time_limit: 10}\n"
                                        "  - {id: b, world: small, goal: '103', time_limit: 10}\n"
                                        "  - {id: c, world: small, goal: '102', time_limit: 10}\n"))
    out = tmp_path / "bench"
    records = run_suite(suite, ["full"], out_dir=out, workers=1, progress=False, episodes_per_process=2)
    assert [r.task for r in records] == ["a", "b", "c"]
    assert all(r.failure_reason != "error" and "worker died" not in r.failure_reason for r in records), records
    procs = []
    for task in "abc":
        log = next((out / "full" / task).glob("attempt-*/episode.jsonl"))
        rec = next(json.loads(line) for line in log.read_text().splitlines() if '"kind": "process"' in line)
        procs.append((rec["pid"], rec["episode_in_process"]))
    assert procs[0][0] == procs[1][0] != procs[2][0], procs
    assert [n for _, n in procs] == [1, 2, 1], procs
