import json
from pathlib import Path
from typing import Any

import pytest

from reasonnav.episode import EpisodeConfig, EpisodeConfigError, GoalError, build_agent, parse_goal, run_episode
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


def _small_robot(cls: Any = None, start: tuple[float, float, float] = (7.6, 1.0, 90.0)) -> tuple[Any, Any]:
    """A simulated robot in the small world (``cls``: a SimRobot subclass) and its detector."""
    from reasonnav.perception.sim_detector import SimDetector, SimDetectorConfig
    from reasonnav.sim.floorplan import Start
    from reasonnav.sim.robot import SimConfig, SimRobot

    plan = load_floorplan("small")
    robot = (cls or SimRobot)(plan, SimConfig(), seed=0,
                              start=Start(floor=plan.start.floor, x=start[0], y=start[1], yaw=start[2]))
    return robot, SimDetector(robot.world.labels, SimDetectorConfig.default(), seed=0)


def test_build_agent_sets_up_blackboard_bank_backends_and_tree(tmp_path: Path):
    import py_trees

    from reasonnav.behaviors import keys
    from reasonnav.behaviors.episode_guard import EpisodeGuard
    from reasonnav.trees.config import TreeConfig
    from reasonnav.trees.root import create_root

    robot, detector = _small_robot()
    try:
        log = EpisodeLog(tmp_path / "log.jsonl", clock=robot.clock)
        agent = build_agent(robot, detector=detector, log=log, goal="103", goal_room="103",
                            ablation="no-signs-people", time_limit=60.0, decision_latency=None, tick=0.2)
        print(py_trees.display.unicode_tree(agent.root))
        bb = agent.blackboard
        assert (bb.get(keys.GOAL), bb.get(keys.GOAL_ROOM), bb.get(keys.GOAL_REACHED)) == ("103", "103", False)
        assert bb.get(keys.TARGET_FLOOR) == 1 and bb.get(keys.FLOOR) == robot.floor() and bb.get(keys.DECISIONS) == 0
        assert agent.bank.hidden_categories == {"sign", "person"}  # the ablation hides them from the decider
        assert agent.config.ablation == "no-signs-people" and agent.config.decision_latency is None
        assert agent.config.time_limit == 60.0 and agent.runner.tick_s == 0.2
        assert agent.backend.name != "closest" and agent.fallback.name == "closest"
        assert isinstance(agent.guard, EpisodeGuard) and agent.guard in list(agent.root.iterate())
        # The same tree as create_root builds from the same configuration.
        same = create_root(TreeConfig(ablation="no-signs-people", goal="103", time_limit=60.0))
        assert [n.name for n in agent.root.iterate()] == [n.name for n in same.iterate()]
        # The runner set the tree up against the robot: it ticks, and the robot clock advances.
        t0 = robot.clock()
        for _ in range(5):
            assert agent.runner.step() == py_trees.common.Status.RUNNING
        assert robot.clock() == pytest.approx(t0 + 1.0, abs=1e-6)
        agent.runner.shutdown()
        # A closest backend has no fallback; a goal floor overrides the room number's.
        agent = build_agent(robot, detector=detector, log=log, goal="Dr. Lee", goal_floor=2, backend_name="closest")
        assert agent.fallback is None and agent.backend.name == "closest"
        assert agent.blackboard.get(keys.TARGET_FLOOR) == 2 and agent.blackboard.get(keys.GOAL_ROOM) is None
        with pytest.raises(ValueError, match="ablation"):
            build_agent(robot, detector=detector, log=log, ablation="no-vlm")
        log.close()
    finally:
        robot.close()


def test_ros_run_agent_builds_the_same_agent_against_any_robot(tmp_path: Path):
    """`reasonnav ros`'s loop (run_agent) on a simulated robot: same agent, its monitoring, a clean stop."""
    from reasonnav.ros.agent_node import run_agent
    from reasonnav.sim.robot import SimRobot
    from reasonnav.types import NavState

    published: dict[str, list[Any]] = {"landmarks": [], "status": []}
    stop = {"flag": False}

    class MonitoredSimRobot(SimRobot):  # the two monitoring calls RosRobot adds to the Robot protocol
        def publish_landmarks(self, bank: Any) -> None:
            published["landmarks"].append(bank)

        def publish_status(self, text: str) -> None:
            published["status"].append(text)
            stop["flag"] = len(published["status"]) >= 4  # Ctrl-C after ~4 s of robot time

    robot, detector = _small_robot(MonitoredSimRobot)
    try:
        result = run_agent(robot, "Room 103", "offline", detector, time_limit=60.0, tick=0.1, out_dir=tmp_path,
                           stop=stop)
    finally:
        robot.close()
    print(result, published["status"][-1])
    assert result["success"] is False and result["failure_reason"] == "interrupted"
    assert 3.0 <= result["duration"] <= 5.0
    assert len(published["landmarks"]) == 4 and "ReasonNav" in published["status"][-1]
    recs = read_log(tmp_path / "episode.jsonl")
    assert recs[0]["kind"] == "episode_start" and recs[0]["transport"] == "ros2" and recs[0]["goal_room"] == "103"
    assert sum(r["kind"] == "pose" for r in recs) == 4
    assert recs[-1]["kind"] == "episode_end" and recs[-1]["failure_reason"] == "interrupted"
    assert robot.navigation_status().state != NavState.ACTIVE  # the goal was cancelled on the way out
