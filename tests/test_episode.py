import json
from pathlib import Path

import pytest

from reasonnav.episode import EpisodeConfig, EpisodeConfigError, GoalError, parse_goal, run_episode
from reasonnav.eplog import EpisodeLog, read_log
from reasonnav.sim.directory import StaffDirectory, normalise_name
from reasonnav.sim.floorplan import load_floorplan


def test_parse_goal_and_config_errors():
    assert parse_goal("3027") == ("3027", "3027")
    assert parse_goal("Room 3027") == ("3027", "3027")
    assert parse_goal("b214") == ("B214", "B214")
    assert parse_goal("Dr. Lee") == ("Dr. Lee", None)
    assert parse_goal(None) == (None, None)
    for bad in ("", "   ", "30;27", "room 3027 please now!", "\x00"):
        with pytest.raises(GoalError, match="neither a room number"):
            EpisodeConfig(world="small", goal=bad)
    with pytest.raises(EpisodeConfigError, match="unknown ablation"):
        EpisodeConfig(ablation="no-vlm")
    with pytest.raises(EpisodeConfigError, match="time_limit"):
        EpisodeConfig(time_limit=-1)
    assert EpisodeConfig(ablation="random").effective_backend == "random"


def test_staff_directory():
    d = StaffDirectory(load_floorplan("small"))
    assert d.lookup("Dr. Lee") == d.lookup("lee") == d.lookup("DR LEE") == "103"
    assert d.lookup("Dr. Who") is None
    assert normalise_name("  Prof. Shenlong Wang ") == "shenlong wang"
    assert "Dr. Lee" in d.names


def test_eplog_appends_and_flushes(tmp_path: Path):
    log = EpisodeLog(tmp_path / "a" / "log.jsonl", clock=lambda: 1.5)
    log.write("pose", x=1.0, arr=float("inf"))
    # Readable before close: flushed as it happens.
    recs = read_log(tmp_path / "a" / "log.jsonl")
    assert recs == [{"t": 1.5, "kind": "pose", "x": 1.0, "arr": "inf"}]
    log.close()


def test_episode_success_log_and_map(tmp_path: Path):
    cfg = EpisodeConfig(world="small", goal="103", start={"x": 7.6, "y": 1.0, "yaw": 90.0}, time_limit=150.0,
                        out_dir=tmp_path / "ep", seed=0)
    lines: list[str] = []
    res = run_episode(cfg, on_progress=lines.append)
    print(res.failure_reason, res.duration, res.distance)
    assert res.success, res.failure_reason
    assert res.failure_reason == ""
    assert 0 < res.duration < 150.0 and res.distance > 0.5
    assert res.decisions >= 1 and res.vlm_calls >= res.decisions
    assert res.map_png is not None and res.map_png.is_file()
    assert lines and "t=" in lines[0] and "skill" in lines[0]
    recs = [json.loads(line) for line in res.log_path.read_text().splitlines()]
    kinds = {r["kind"] for r in recs}
    assert {"episode_start", "decision", "pose", "skill", "attach", "episode_end"} <= kinds
    dec = next(r for r in recs if r["kind"] == "decision")
    assert dec["snapshot"] and Path(dec["image"]).is_file() and dec["record"]["prompt"]
    assert recs[-1]["kind"] == "episode_end" and recs[-1]["success"] is True


def test_episode_unknown_room_times_out_cleanly(tmp_path: Path):
    cfg = EpisodeConfig(world="small", goal="999", start={"x": 6.0, "y": 1.2, "yaw": 0.0}, time_limit=20.0,
                        out_dir=tmp_path / "ep")
    res = run_episode(cfg)
    assert not res.success and res.failure_reason == "timeout"
    assert 20.0 <= res.duration <= 21.0
    assert read_log(res.log_path)[-1]["failure_reason"] == "timeout"


def test_audio_speech_without_a_model_is_a_clear_error(tmp_path: Path, monkeypatch):
    from reasonnav.speech import SpeechUnavailable

    monkeypatch.delenv("REASONNAV_VOSK_MODEL", raising=False)
    cfg = EpisodeConfig(world="small", goal="103", speech="audio", time_limit=5.0, out_dir=tmp_path / "ep")
    with pytest.raises(SpeechUnavailable, match="REASONNAV_VOSK_MODEL|espeak"):
        run_episode(cfg)
