from pathlib import Path

import py_trees
import pytest
from py_trees.common import Status

from reasonnav.trees.config import TreeConfig, TreeConfigError
from reasonnav.trees.display import dot_available, show_tree, write_tree_files
from reasonnav.trees.harness import SimHarness
from reasonnav.trees.root import create_root
from reasonnav.trees.runner import TreeRunner


def test_root_builds_without_a_robot_and_draws(tmp_path: Path):
    root = create_root(TreeConfig())
    assert isinstance(root, py_trees.composites.Parallel)
    assert isinstance(root.policy, py_trees.common.ParallelPolicy.SuccessOnOne)
    names = [n.name for n in root.iterate()]
    for expected in ("LowLevelStream", "EpisodeGuard", "ChooseLandmark", "Door skill", "Sign skill",
                     "Person skill", "Frontier skill", "Elevator skill", "Get task"):
        assert expected in names
    lines: list[str] = []
    text = show_tree(out_dir=tmp_path, printer=lines.append)
    assert "Dispatch on category" in text
    assert (tmp_path / "reasonnav_tree.dot").is_file()
    if dot_available():
        assert (tmp_path / "reasonnav_tree.png").is_file()
    else:
        assert any("Graphviz 'dot' is not installed" in line for line in lines)
    assert write_tree_files(root, tmp_path / "again")["dot"].endswith(".dot")
    with pytest.raises(TreeConfigError, match="unknown ablation"):
        TreeConfig(ablation="no-vlm")
    assert TreeConfig(ablation="no-signs-people").hidden_categories == {"sign", "person"}


def _run_root(h: SimHarness, cfg: TreeConfig, max_time: float) -> tuple[py_trees.behaviour.Behaviour, TreeRunner]:
    root = create_root(cfg)
    runner = TreeRunner(root, h.robot, tick=0.1, log=h.log, bank=h.bank, backend=h.backend, stream=h.stream,
                        config=cfg)
    runner.run(max_time=max_time)
    return root, runner


def test_root_completes_a_small_episode_on_the_offline_backend():
    cfg = TreeConfig(time_limit=120.0)
    h = SimHarness("small", start=(7.6, 1.0, 90.0), goal="103", config=cfg, detector="default")
    try:
        root, runner = _run_root(h, cfg, max_time=130.0)
        print(runner.ascii())
        assert root.status == Status.SUCCESS
        assert h.bb.get("goal_reached") is True
        read = [r for r in h.log.of_kind("attach") if r.get("label") == "103"]
        assert read, "the goal label was read from pixels"
        assert h.log.of_kind("decision")
        assert h.robot.clock() < 120.0
    finally:
        h.close()


def test_root_fails_cleanly_at_the_time_limit_when_the_goal_does_not_exist():
    cfg = TreeConfig(time_limit=25.0)
    h = SimHarness("small", start=(6.0, 1.2, 0.0), goal="999", config=cfg)
    try:
        root, runner = _run_root(h, cfg, max_time=60.0)
        assert root.status == Status.FAILURE
        guard = next(n for n in root.iterate() if n.name == "EpisodeGuard")
        assert guard.reason == "timeout"
        assert 25.0 <= h.robot.clock() <= 26.0
        # Everything the root started was stopped: no navigation goal is left running.
        assert not h.robot.navigation_status().state.value == "active"
    finally:
        h.close()


def test_root_asks_the_nearest_person_for_the_task_when_no_goal_is_given():
    cfg = TreeConfig(time_limit=60.0)
    h = SimHarness("small", start=(6.0, 1.2, 0.0), goal=None, config=cfg, task_goal="103")
    try:
        root = create_root(cfg)
        runner = TreeRunner(root, h.robot, tick=0.1, log=h.log, bank=h.bank, backend=h.backend, stream=h.stream,
                            config=cfg)
        runner.run(max_time=60.0, until=lambda: h.bb.get("goal_room") is not None)
        said = [d["text"] for d in h.robot.dialogue if d["speaker"] == "robot"]
        assert said[0] == "Hi, I am a delivery robot! How can I help you?"
        assert h.bb.get("goal_room") == "103" and h.bb.get("goal") == "103"
        assert h.log.of_kind("goal_update")
        runner.shutdown()
    finally:
        h.close()
