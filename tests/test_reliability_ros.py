"""The ROS agent under a dead robot: kill -9 the simulator node while ``reasonnav ros --use-sim-time``
runs; the agent must end the episode "robot not responding: <topics>" and shut down cleanly
(it used to hang forever: /clock stopped, so the robot clock never reached the time limit).

ROS isolation: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a private ROS_DOMAIN_ID, inherited by
both subprocesses; both are killed in a finally.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from reasonnav.ros.env import isolate_ros_graph, private_domain_id

pytestmark = pytest.mark.ros


def _wait_line(proc: subprocess.Popen, word: str, wall: float) -> str:
    assert proc.stdout is not None
    t0 = time.monotonic()
    seen = []
    while time.monotonic() - t0 < wall and proc.poll() is None:
        line = proc.stdout.readline()
        seen.append(line)
        if word in line:
            return line
    raise AssertionError(f"{word!r} never printed: {''.join(seen)[-2000:]}")


def test_a_dead_simulator_ends_the_ros_episode_cleanly(tmp_path: Path) -> None:
    isolate_ros_graph(private_domain_id(os.getpid() + 37))  # a graph apart from other ROS tests
    env = dict(os.environ)
    sim = subprocess.Popen([sys.executable, "-m", "reasonnav.ros.sim_node", "--world", "small", "--real-time-factor",
                            "2"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    agent = None
    try:
        _wait_line(sim, "ready", 120)
        agent = subprocess.Popen(
            [sys.executable, "-m", "reasonnav.ros.agent_node", "--goal", "104", "--world", "small", "--use-sim-time",
             "--time-limit", "600", "--input-timeout", "3", "--out", str(tmp_path)],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
        )
        _wait_line(agent, "topics up", 120)
        time.sleep(2.0)  # a few ticks of the tree
        os.kill(sim.pid, signal.SIGKILL)
        sim.wait(timeout=30)
        out, _ = agent.communicate(timeout=180)  # a hang fails here
        print(out[-3000:])
        assert agent.returncode == 1, out[-2000:]  # the episode ran and failed
        assert "robot not responding: " in out and "/odom" in out
        assert "Traceback" not in out
        records = [json.loads(line) for line in (tmp_path / "episode.jsonl").read_text().splitlines() if line]
        kinds = [r.get("kind") for r in records]
        assert "robot_not_responding" in kinds and kinds[-1] == "episode_end"
        assert records[-1]["failure_reason"].startswith("robot not responding")
    finally:
        for p in (agent, sim):
            if p is not None and p.poll() is None:
                p.kill()
                p.communicate()
