"""SimBridge in one process: a real pybullet SimRobot published over ROS 2, checked by a plain rclpy node.

ROS isolation (no conftest): ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a private ROS_DOMAIN_ID
(from the pid) are set before rclpy is initialised.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pytest

from reasonnav.ros.env import isolate_ros_graph

isolate_ros_graph()

import rclpy  # noqa: E402
from action_msgs.msg import GoalStatusArray  # noqa: E402
from action_msgs.srv import CancelGoal  # noqa: E402
from geometry_msgs.msg import PoseStamped, Twist  # noqa: E402
from nav_msgs.msg import OccupancyGrid as GridMsg  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import CameraInfo, Image, JointState, LaserScan  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from reasonnav.ros import convert  # noqa: E402
from reasonnav.ros.env import ensure_init  # noqa: E402
from reasonnav.ros.robot import _qos  # noqa: E402
from reasonnav.ros.sim_node import SimBridge, build_sim_parser  # noqa: E402
from reasonnav.sim.floorplan import load_floorplan  # noqa: E402
from reasonnav.sim.robot import SimConfig, SimRobot  # noqa: E402
from reasonnav.types import NavState, Pose2D  # noqa: E402

pytestmark = pytest.mark.ros


@pytest.fixture(scope="module")
def rig() -> Any:
    ensure_init()
    sim = SimRobot(load_floorplan("small"), SimConfig(), seed=1)
    node = rclpy.create_node("test_bridge")
    bridge = SimBridge(sim, node)
    probe = rclpy.create_node("test_probe")
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    ex.add_node(probe)
    got: dict[str, list[Any]] = {}

    def keep(name: str) -> Any:
        return lambda m: got.setdefault(name, []).append(m)

    for name, mtype, topic, qos in [
        ("clock", Clock, "/clock", "default"), ("map", GridMsg, "/map", "latched"),
        ("odom", Odometry, "/odom", "default"),
        ("scan", LaserScan, "/scan", "default"), ("rgb", Image, "/camera/color/image_raw", "default"),
        ("depth", Image, "/camera/depth/image_raw", "default"), ("info", CameraInfo, "/camera/color/camera_info",
                                                                  "default"),
        ("seg", Image, "/camera/segmentation", "default"), ("joints", JointState, "/joint_states", "default"),
        ("status", GoalStatusArray, "/navigate_to_pose/_action/status", "default"),
        ("full", Image, "/camera/full/image", "default"), ("button", String, "/buttons/result", "default"),
    ]:
        probe.create_subscription(mtype, topic, keep(name), _qos(qos))
    pubs = {
        "goal": probe.create_publisher(PoseStamped, "/goal_pose", _qos("default")),
        "twist": probe.create_publisher(Twist, "/cmd_vel", _qos("default")),
        "head": probe.create_publisher(JointState, "/pan_tilt/command", _qos("default")),
        "capture": probe.create_publisher(String, "/camera/capture", _qos("default")),
        "press": probe.create_publisher(String, "/buttons/press", _qos("default")),
    }
    cancel = probe.create_client(CancelGoal, "/navigate_to_pose/_action/cancel_goal")

    def run(sim_seconds: float, until: Any = None) -> None:
        steps = int(round(sim_seconds / 0.05))
        for _ in range(steps):
            for _ in range(20):
                ex.spin_once(timeout_sec=0.0)
            bridge.step(0.05)
            if until is not None and until():
                break
        for _ in range(40):
            ex.spin_once(timeout_sec=0.005)

    t0 = time.monotonic()
    while time.monotonic() - t0 < 5.0 and pubs["goal"].get_subscription_count() == 0:
        ex.spin_once(timeout_sec=0.05)
    yield {"sim": sim, "bridge": bridge, "got": got, "pubs": pubs, "run": run, "cancel": cancel, "ex": ex}
    ex.shutdown(timeout_sec=0.5)
    probe.destroy_node()
    node.destroy_node()
    sim.close()


def test_state_topics_match_the_simulator(rig: Any) -> None:
    sim, got = rig["sim"], rig["got"]
    rig["run"](1.0)
    rig["bridge"].publish_state(force=True)  # everything now, so it can be compared exactly
    rig["run"](0.0)
    for name in ("clock", "map", "odom", "scan", "rgb", "depth", "info", "seg", "joints"):
        assert got.get(name), f"nothing on {name}"
    assert convert.stamp_to_sec(got["clock"][-1].clock) == pytest.approx(sim.clock(), abs=0.051)
    odom = convert.pose_to_pose2d(got["odom"][-1].pose.pose)
    assert odom.distance_to(sim.pose()) < 1e-6
    grid = convert.occupancy_from_msg(got["map"][-1])
    own = sim.occupancy()
    assert grid.shape == own.shape and grid.origin == pytest.approx(own.origin)
    assert np.array_equal(grid.data, own.data)
    assert own.free_mask().sum() > 1000  # the map has free space seen by the lidar
    frame = sim.camera_frame()
    rgb = convert.image_to_rgb(got["rgb"][-1])
    assert rgb.shape == frame.rgb.shape
    depth = convert.image_to_depth(got["depth"][-1])
    assert np.isfinite(depth).mean() > 0.5
    assert convert.camera_info_intrinsics(got["info"][-1]) == pytest.approx(frame.intrinsics)
    scan = got["scan"][-1]
    assert len(scan.ranges) == len(sim.scan().ranges)


def test_goal_pose_moves_the_robot_and_reports_success(rig: Any) -> None:
    sim, got = rig["sim"], rig["got"]
    start = sim.pose()
    rig["pubs"]["goal"].publish(convert.pose2d_to_pose_stamped(Pose2D(3.0, 1.2, 0.0), "map", sim.clock()))
    rig["run"](20.0, until=lambda: sim.navigation_status().done)
    assert sim.navigation_status().state == NavState.SUCCEEDED
    assert sim.pose().distance_to((3.0, 1.2)) < 0.35 < start.distance_to((3.0, 1.2))
    rig["run"](0.2)
    assert got["status"][-1].status_list[-1].status == 4  # SUCCEEDED


def test_cancel_service_and_cmd_vel(rig: Any) -> None:
    sim, ex = rig["sim"], rig["ex"]
    rig["pubs"]["goal"].publish(convert.pose2d_to_pose_stamped(Pose2D(9.0, 1.2, 0.0), "map", sim.clock()))
    rig["run"](1.0)
    assert sim.navigation_status().state == NavState.ACTIVE
    future = rig["cancel"].call_async(CancelGoal.Request())
    t0 = time.monotonic()
    while not future.done() and time.monotonic() - t0 < 5.0:
        rig["run"](0.05)
    assert future.done() and len(future.result().goals_canceling) == 1
    assert sim.navigation_status().state == NavState.CANCELED
    rig["run"](1.0)
    # an in-place turn by velocity command
    yaw0 = sim.pose().yaw
    tw = Twist()
    tw.angular.z = 0.6
    for _ in range(30):
        rig["pubs"]["twist"].publish(tw)
        rig["run"](0.1)
    turned = math.remainder(sim.pose().yaw - yaw0, 2 * math.pi)
    assert 0.8 < turned < 2.5
    rig["pubs"]["twist"].publish(Twist())
    rig["run"](1.0)
    y1 = sim.pose().yaw
    rig["run"](1.0)
    assert abs(math.remainder(sim.pose().yaw - y1, 2 * math.pi)) < 0.02  # stopped
    del ex


def test_head_capture_and_buttons(rig: Any) -> None:
    sim, got = rig["sim"], rig["got"]
    js = JointState()
    js.name, js.position = ["pan_joint", "tilt_joint"], [0.6, -0.2]
    rig["pubs"]["head"].publish(js)
    rig["run"](2.0)
    assert sim.pan_tilt() == pytest.approx((0.6, -0.2), abs=0.02)
    last = got["joints"][-1]
    assert list(last.position) == pytest.approx([0.6, -0.2], abs=0.02)
    rig["pubs"]["capture"].publish(String(data="now"))
    rig["run"](0.5)
    assert got.get("full") and (got["full"][-1].width, got["full"][-1].height) == (960, 720)
    rig["pubs"]["press"].publish(String(data="call"))
    rig["run"](0.3)
    assert got["button"][-1].data == '{"target": "call", "pressed": false}'  # the small world has no elevator


def test_cli_parser_has_help() -> None:
    p = build_sim_parser()
    args = p.parse_args(["--ros", "--world", "hospital", "--real-time-factor", "0"])
    assert args.world == "hospital" and args.real_time_factor == 0.0 and args.ros
