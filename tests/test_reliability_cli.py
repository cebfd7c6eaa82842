"""User mistakes on the command line: one line, exit code 2, before any clock starts.

Impossible goals (room absent, name not in the directory, a floor no elevator reaches), start poses
inside a wall / outside / NaN, an --out that is a file, --base-url schemes and plain http to a
remote host, credentials in messages, error types.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from reasonnav.cli import check_base_url, main
from reasonnav.errors import (
    OutputPathError,
    StartPoseError,
    UnreachableGoalError,
    UrlError,
    is_user_error,
    redact,
    user_message,
)
from reasonnav.sim.floorplan import load_floorplan
from reasonnav.sim.goalcheck import check_goal, check_start


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    code = main(args)
    cap = capsys.readouterr()
    return code, cap.out + cap.err


def test_goal_check_finds_possible_goals() -> None:
    plan = load_floorplan("two_floor")
    upstairs = next(f for f in plan.floors if f.level != plan.start.floor).rooms[0].number
    found = check_goal(plan, upstairs)
    assert found is not None and found.floors_path == (plan.start.floor, found.floor)
    hospital = load_floorplan("hospital")
    assert check_goal(hospital, "Dr. Lee").via_directory  # type: ignore[union-attr]
    assert check_goal(hospital, "Room 3027").room == "3027"  # type: ignore[union-attr]
    assert check_goal(hospital, None) is None  # the task is asked from a person


def test_impossible_goals_are_refused() -> None:
    hospital = load_floorplan("hospital")
    with pytest.raises(UnreachableGoalError, match="not in floor plan"):
        check_goal(hospital, "9999")
    with pytest.raises(UnreachableGoalError, match="staff directory"):
        check_goal(hospital, "Dr. Nobody")
    plan = load_floorplan("two_floor")
    cut = plan.model_copy(update={"elevators": []})  # no elevator: the other floor is unreachable
    upstairs = next(f for f in plan.floors if f.level != plan.start.floor).rooms[0].number
    with pytest.raises(UnreachableGoalError, match="no elevator connects"):
        check_goal(cut, upstairs)


@pytest.mark.parametrize("goal", ["9999", "Dr. Nobody"])
def test_run_refuses_an_impossible_goal_before_the_clock_starts(goal: str, tmp_path: Path,
                                                                capsys: pytest.CaptureFixture[str]) -> None:
    code, text = _run(["run", "--world", "hospital", "--goal", goal, "--out", str(tmp_path / "o"), "--quiet"], capsys)
    assert code == 2 and "the task is impossible" in text and "Traceback" not in text
    assert not (tmp_path / "o" / "episode.jsonl").exists()


def test_world_validate_checks_a_goal(capsys: pytest.CaptureFixture[str]) -> None:
    code, text = _run(["world", "validate", "two_floor", "--goal", "201"], capsys)
    assert code == 0 and "room 201 on floor 2" in text
    code, text = _run(["world", "validate", "hospital", "--goal", "Dr. Nobody"], capsys)
    assert code == 2 and "staff directory" in text


@pytest.mark.parametrize(("start", "words"), [("1.5,2.5", "inside a wall"), ("0.1,1.2", "closer than"),
                                             ("1e6,0", "outside the building"), ("nan,1", "finite"),
                                             ("1,inf", "finite"), ("1,1.2,0,7", "floor 7")])
def test_bad_start_poses_are_user_errors(start: str, words: str, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    code, text = _run(["run", "--world", "small", "--goal", "104", "--start", start, "--out", str(tmp_path / "o"),
                       "--quiet"], capsys)
    assert code == 2 and words in text and "Traceback" not in text, text
    plan = load_floorplan("small")
    with pytest.raises(StartPoseError):
        check_start(plan, float("nan"), 1.0)


def test_out_that_is_a_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "file"
    f.write_text("x")
    code, text = _run(["run", "--world", "small", "--goal", "104", "--out", str(f), "--quiet"], capsys)
    assert code == 2 and "is a file" in text
    code, text = _run(["run", "--world", "small", "--goal", "104", "--out", str(f / "sub"), "--quiet"], capsys)
    assert code == 2 and "is a file" in text
    from reasonnav.cli import check_out_dir

    with pytest.raises(OutputPathError):
        check_out_dir(f)


def test_base_url_schemes_and_plain_http(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    for bad in ("ftp://example.com/v1", "file:///etc/passwd", "localhost:8000", "http://"):
        with pytest.raises(UrlError):
            check_base_url(bad)
    with pytest.raises(UrlError, match="plain http to another host"):
        check_base_url("http://example.com/v1")
    assert check_base_url("http://example.com/v1", allow_insecure=True)
    for ok in ("https://example.com/v1", "http://localhost:8000/v1", "http://127.0.0.1:8000/v1", "http://[::1]:80/v1"):
        assert check_base_url(ok) == ok
    monkeypatch.setenv("OPENAI_API_KEY", "sk-test-secret-123456789")
    code, text = _run(["run", "--world", "small", "--goal", "104", "--backend", "openai", "--base-url",
                       "http://alice:hunter2@example.com/v1", "--quiet"], capsys)
    assert code == 2 and "--allow-insecure-http" in text
    assert "hunter2" not in text and "alice" not in text and "***@example.com" in text


def test_credentials_are_redacted_in_messages(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("OPENAI_API_KEY", "sk-abcdefghijklmnopqrstuvwx")
    msg = user_message(RuntimeError("HTTP 401 from https://bob:pw@api.example.com/v1 with Bearer "
                                    "sk-abcdefghijklmnopqrstuvwx and ?api_key=zzz"))
    assert "pw" not in msg.split("***")[0] and "sk-abcdefghijklmnopqrstuvwx" not in msg and "zzz" not in msg
    assert "0123456789abcdef" not in redact("token sk-proj-0123456789abcdef")
    assert len(user_message(ValueError("x" * 1_000_000))) <= 2000


def test_every_user_mistake_has_an_error_type() -> None:
    from reasonnav.sim.robot import SimRobotError

    for exc in (SimRobotError("start collides"), FileNotFoundError(2, "No such file", "x.yaml"),
                IsADirectoryError(21, "Is a directory", "d"), PermissionError(13, "Permission denied", "p"),
                StartPoseError("s"), UrlError("u"), UnreachableGoalError("g"), OutputPathError("o")):
        assert is_user_error(exc), exc
    assert not is_user_error(RuntimeError("a bug"))
    missing = FileNotFoundError(2, "No such file or directory", "x.yaml")
    assert user_message(missing) == "No such file or directory: x.yaml"


def test_ros_arguments_are_checked_before_waiting_for_topics(tmp_path: Path) -> None:
    f = tmp_path / "file"
    f.write_text("x")
    for args, words in ((["--goal", "3027", "--world", "hospital", "--domain-id", "500"], "0..232"),
                        (["--goal", "9999", "--world", "hospital"], "not in floor plan"),
                        (["--goal", "3027", "--world", "hospital", "--time-limit", "-1"], "--time-limit"),
                        (["--goal", "3027", "--world", "hospital", "--backend", "bogus"], "bogus"),
                        (["--goal", "3027", "--world", "hospital", "--out", str(f)], "is a file"),
                        (["--goal", "3027", "--detector", "owl"], "--owl-model"),
                        (["--goal", "3027", "--detector", "owl", "--owl-model", str(tmp_path / "nope")],
                         "does not exist")):
        # --wait 600: a check that came after the topic wait would time the test out instead
        res = subprocess.run([sys.executable, "-m", "reasonnav.cli", "ros", *args, "--wait", "600"],
                             capture_output=True, text=True, timeout=120)
        assert res.returncode == 2, (args, res.stdout[-500:], res.stderr[-1500:])
        assert words in res.stderr and "Traceback" not in res.stderr, (args, res.stderr[-1500:])


def test_owl_detector_wiring(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import argparse

    from reasonnav.perception.detector import DetectorUnavailable
    from reasonnav.ros.agent_node import _detector, build_ros_parser, detector_choice

    args = build_ros_parser().parse_args(["--detector", "owl", "--owl-model", str(tmp_path / "missing")])
    with pytest.raises(DetectorUnavailable, match="does not exist"):
        _detector(args)
    # The ROS parameters choose it too (-p detector:=owl -p owl_model:=DIR); the flag wins over them.
    plain = build_ros_parser().parse_args([])
    assert detector_choice(plain, {"detector": "owl", "owl_model": "/w"}) == ("owl", "/w")
    assert detector_choice(plain, {"detector": "", "owl_model": ""}) == ("sim", None)
    assert detector_choice(args, {"detector": "hog"})[0] == "owl"
    # A folder that looks like a checkpoint reaches OwlDetector with its path (no TypeError): what is
    # missing then is the weights or the transformers package, said in one line.
    ckpt = tmp_path / "owl"
    ckpt.mkdir()
    (ckpt / "config.json").write_text('{"model_type": "owlvit"}')
    with pytest.raises(DetectorUnavailable, match="transformers|cannot load OWL weights"):
        _detector(argparse.Namespace(**{**vars(args), "owl_model": str(ckpt)}))
    code, text = _run(["run", "--world", "small", "--goal", "104", "--detector", "owl", "--owl-model",
                       str(tmp_path / "missing"), "--out", str(tmp_path / "o"), "--quiet"], capsys)
    assert code == 2 and "no such folder" in text
    code, text = _run(["run", "--world", "small", "--goal", "104", "--detector", "owl", "--quiet"], capsys)
    assert code == 2 and "--owl-model" in text
