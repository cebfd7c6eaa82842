"""Two processes over loopback DDS: the simulator node in a subprocess, a RosRobot in the test.

ROS isolation (no conftest): ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a private ROS_DOMAIN_ID
(from the pid) are set before rclpy is initialised; the subprocess inherits them. The subprocess
is always terminated (then killed) in a finally.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from typing import Any

import pytest

from reasonnav.ros.env import isolate_ros_graph

DOMAIN = isolate_ros_graph()

import rclpy  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import LaserScan  # noqa: E402

from reasonnav.ros.env import ensure_init  # noqa: E402
from reasonnav.ros.robot import RosRobot, _qos  # noqa: E402
from reasonnav.types import NavState, Pose2D  # noqa: E402

pytestmark = pytest.mark.ros


@pytest.fixture(scope="module")
def sim_process() -> Any:
    env = dict(os.environ)
    proc = subprocess.Popen(
        [sys.executable, "-m", "reasonnav.ros.sim_node", "--world", "small", "--seed", "2", "--real-time-factor", "2"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
    )
    try:
        line = proc.stdout.readline() if proc.stdout else ""
        t0 = time.monotonic()
        while "ready" not in line and time.monotonic() - t0 < 60 and proc.poll() is None:
            line = proc.stdout.readline() if proc.stdout else ""
        assert "ready" in line, f"sim node did not start: {line!r}"
        yield proc
    finally:
        proc.terminate()
        try:
            out, _ = proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, _ = proc.communicate()
        print("sim node output:", out[-2000:] if out else "")


@pytest.fixture(scope="module")
def robot(sim_process: Any) -> Any:
    ensure_init()
    # Generous capture timeout: a loaded 2-core CI machine can take seconds to render and ship 960x720.
    r = RosRobot(node_name="test_agent", use_sim_time=True, parameters={"capture_timeout": 20.0})
    try:
        r.wait_for_topics(timeout=30.0)
        yield r
    finally:
        r.shutdown()


def _until(robot: RosRobot, cond: Any, wall: float) -> bool:
    t0 = time.monotonic()
    while time.monotonic() - t0 < wall:
        if cond():
            return True
        robot.spin_once(0.1)
    return bool(cond())


def test_topics_arrive_on_a_plain_subscriber(sim_process: Any) -> None:
    ensure_init()
    node = rclpy.create_node("test_plain_listener")
    got: dict[str, int] = {}
    for name, mtype, topic in (("clock", Clock, "/clock"), ("odom", Odometry, "/odom"), ("scan", LaserScan, "/scan")):
        node.create_subscription(mtype, topic, lambda m, n=name: got.__setitem__(n, got.get(n, 0) + 1), _qos("sensor"))
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 20 and not all(got.get(k, 0) >= 3 for k in ("clock", "odom", "scan")):
            rclpy.spin_once(node, timeout_sec=0.1)
        assert all(got.get(k, 0) >= 3 for k in ("clock", "odom", "scan")), got
    finally:
        node.destroy_node()


def test_robot_state_over_ros(robot: RosRobot) -> None:
    assert robot.clock() > 0.0  # sim time from /clock
    assert robot.pose().distance_to((1.0, 1.2)) < 0.2  # the small world's start
    assert _until(robot, lambda: robot.floor() == 1, 5.0)
    # the first /map may predate the first scan; the next one (1 s of sim time later) has free space
    assert _until(robot, lambda: robot.occupancy().free_mask().sum() > 500, 10.0)
    assert _until(robot, lambda: (f := robot.camera_frame()) is not None and f.segmentation is not None, 10.0)
    frame = robot.camera_frame()
    assert frame is not None and frame.rgb.shape == (240, 320, 3) and frame.depth.shape == (240, 320)
    # the camera pose comes from the simulator: 1.45 m up, looking East
    assert frame.world_T_cam[2, 3] == pytest.approx(1.45, abs=0.05)
    assert frame.world_T_cam[0, 2] > 0.9
    scan = robot.scan()
    assert scan is not None and len(scan.ranges) == 360


def test_goal_rotate_and_cancel(robot: RosRobot) -> None:
    robot.navigate_to(Pose2D(4.0, 1.2, 0.0), tolerance=0.3)
    assert _until(robot, lambda: robot.navigation_status().done, 60.0)
    st = robot.navigation_status()
    assert st.state == NavState.SUCCEEDED, st
    assert robot.pose().distance_to((4.0, 1.2)) <= 0.3
    yaw0 = robot.pose().yaw
    robot.rotate(math.pi / 2)
    assert _until(robot, lambda: robot.navigation_status().done, 30.0)
    assert robot.navigation_status().state == NavState.SUCCEEDED
    assert abs(math.remainder(robot.pose().yaw - yaw0 - math.pi / 2, 2 * math.pi)) < 0.15
    robot.navigate_to(Pose2D(10.0, 1.2, 0.0))
    robot.spin_once(1.0)
    assert robot.navigation_status().state == NavState.ACTIVE
    robot.cancel()
    assert robot.navigation_status().state == NavState.CANCELED
    robot.spin_once(2.0)
    p = robot.pose()
    robot.spin_once(1.0)
    assert robot.pose().distance_to(p) < 0.05  # the base stopped


def test_pan_tilt_capture_and_speech(robot: RosRobot) -> None:
    robot.set_pan_tilt(0.4, 0.1)
    assert _until(robot, lambda: robot.pan_tilt_reached(0.02), 10.0)
    assert robot.pan_tilt() == pytest.approx((0.4, 0.1), abs=0.02)
    full = robot.camera_frame(full_resolution=True)
    assert full is not None and full.rgb.shape == (720, 960, 3)
    robot.set_pan_tilt(0.0, 0.0)
    # walk up to Nurse Kim (9.0, 1.2) and ask
    robot.navigate_to(Pose2D(7.6, 1.2, 0.0), tolerance=0.3)
    assert _until(robot, lambda: robot.navigation_status().done, 60.0)
    assert robot.navigation_status().state == NavState.SUCCEEDED
    robot.say("Hi, I am a delivery robot! Do you know where Room 103 is?")
    assert robot.speaking()
    assert _until(robot, lambda: not robot.speaking(), 20.0)
    robot.listen(10.0)
    assert robot.heard() is None
    assert _until(robot, lambda: robot.heard() is not None, 20.0)
    reply = robot.heard()
    assert reply, "the nurse did not answer"
    print("nurse:", reply)


@pytest.mark.slow
def test_small_building_episode_over_ros(tmp_path: Any) -> None:
    """The whole agent (`reasonnav ros`) finds room 104 through the simulator node (about 40 s wall)."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(DOMAIN % 101 + 1)  # a graph of its own, apart from the module's sim node
    sim = subprocess.Popen([sys.executable, "-m", "reasonnav.ros.sim_node", "--world", "small", "--real-time-factor",
                            "3"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    try:
        assert sim.stdout is not None
        line = sim.stdout.readline()
        while "ready" not in line and sim.poll() is None:
            line = sim.stdout.readline()
        agent = subprocess.run(
            [sys.executable, "-m", "reasonnav.ros.agent_node", "--goal", "104", "--world", "small", "--use-sim-time",
             "--time-limit", "300", "--out", str(tmp_path)],
            capture_output=True, text=True, env=env, timeout=300,
        )
        print(agent.stdout[-2000:], agent.stderr[-2000:])
        assert agent.returncode == 0
        assert '"success": true' in agent.stdout
        assert (tmp_path / "episode.jsonl").exists()
    finally:
        sim.terminate()
        try:
            sim.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            sim.kill()
            sim.communicate()
