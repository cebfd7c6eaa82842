"""``reasonnav ros --record bag``: the agent on ROS 2 topics records the same bag (no ground truth).

The simulator node serves the small world over loopback DDS in a subprocess (private domain);
the agent node runs a short episode in another and writes ``<out>/bag``; mcap's reader reads it.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

from reasonnav.record import TOPICS
from reasonnav.ros.env import isolate_ros_graph

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def test_agent_node_records_a_bag(tmp_path: Path) -> None:
    from mcap.reader import make_reader

    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(isolate_ros_graph() % 101 + 103)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    sim = subprocess.Popen([sys.executable, "-m", "reasonnav.ros.sim_node", "--world", "small", "--real-time-factor",
                            "3"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    try:
        assert sim.stdout is not None
        line = sim.stdout.readline()
        while "ready" not in line and sim.poll() is None:
            line = sim.stdout.readline()
        agent = subprocess.run(
            [sys.executable, "-m", "reasonnav.ros.agent_node", "--goal", "104", "--world", "small", "--use-sim-time",
             "--time-limit", "15", "--out", str(tmp_path), "--record", "bag"],
            capture_output=True, text=True, env=env, timeout=300,
        )
        print(agent.stdout[-2000:], agent.stderr[-2000:])
        assert agent.returncode in (0, 1) and "Traceback" not in agent.stderr
    finally:
        sim.terminate()
        try:
            sim.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            sim.kill()
            sim.communicate()
    counts: Counter[str] = Counter()
    with (tmp_path / "bag" / "bag.mcap").open("rb") as f:
        for _schema, channel, _message in make_reader(f).iter_messages():
            counts[channel.topic] += 1
    print(dict(counts))
    assert "/ground_truth/pose" not in counts  # a robot has no ground truth
    for topic in ("/camera/image_raw/compressed", "/camera/camera_info", "/scan", "/map", "/odom", "/tf", "/tree",
                  "/landmarks", "/episode/log"):
        assert counts[topic] > 0, topic
    assert set(counts) <= set(TOPICS)
