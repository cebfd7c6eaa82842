"""RosRobot unit tests: message conversions, parameters, topic timeouts, in-process topic caching.

ROS isolation (no conftest): the module sets ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a private
ROS_DOMAIN_ID derived from the pid *before* rclpy is initialised (reasonnav.ros.env.isolate_ros_graph).
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from reasonnav.ros.env import isolate_ros_graph, private_domain_id

isolate_ros_graph()

import rclpy  # noqa: E402
from geometry_msgs.msg import PoseWithCovarianceStamped  # noqa: E402
from nav_msgs.msg import OccupancyGrid as GridMsg  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from sensor_msgs.msg import Image  # noqa: E402

from reasonnav.ros import convert  # noqa: E402
from reasonnav.ros.env import ensure_init  # noqa: E402
from reasonnav.ros.robot import PARAMETERS, RosRobot, RosTopicTimeout, _qos  # noqa: E402
from reasonnav.types import LaserScan, OccupancyGrid, Pose2D  # noqa: E402

pytestmark = pytest.mark.ros


# -- conversions ------------------------------------------------------------------------------
def test_occupancy_round_trip_keeps_row_zero_south() -> None:
    data = np.full((3, 4), -1, dtype=np.int8)
    data[0, 0] = 100  # south-west cell
    data[2, 3] = 0  # north-east cell
    grid = OccupancyGrid(data, 0.5, (-1.0, 2.0), stamp=3.25)
    msg = convert.occupancy_to_msg(grid)
    assert (msg.info.width, msg.info.height) == (4, 3)
    # nav_msgs row-major from the origin: index 0 is the origin cell, the last is the far corner
    assert msg.data[0] == 100 and msg.data[-1] == 0
    back = convert.occupancy_from_msg(msg)
    assert np.array_equal(back.data, data)
    assert back.origin == (-1.0, 2.0) and back.resolution == 0.5 and back.stamp == pytest.approx(3.25)
    # the occupied cell is the one at the origin's lower-left
    assert back.world_to_cell(-0.9, 2.1) == (0, 0)


def test_occupancy_bad_messages_raise() -> None:
    msg = convert.occupancy_to_msg(OccupancyGrid(np.zeros((2, 2), np.int8), 0.1, (0.0, 0.0)))
    msg.info.width = 3
    with pytest.raises(convert.RosConversionError, match="width\\*height"):
        convert.occupancy_from_msg(msg)
    msg = convert.occupancy_to_msg(OccupancyGrid(np.zeros((2, 2), np.int8), 0.1, (0.0, 0.0)))
    msg.info.origin.orientation = convert.yaw_to_quaternion(0.5)
    with pytest.raises(convert.RosConversionError, match="rotated"):
        convert.occupancy_from_msg(msg)


@pytest.mark.parametrize("yaw", [0.0, 0.3, -1.2, math.pi - 1e-6, -math.pi + 1e-3, 2.5])
def test_quaternion_yaw_round_trip(yaw: float) -> None:
    assert convert.quaternion_to_yaw(convert.yaw_to_quaternion(yaw)) == pytest.approx(yaw, abs=1e-9)


def test_matrix_quaternion_round_trip() -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        r = convert.quaternion_to_matrix(*q)
        t = np.eye(4)
        t[:3, :3] = r
        t[:3, 3] = rng.normal(size=3)
        back = convert.pose_to_matrix(convert.matrix_to_pose(t))
        assert np.allclose(back, t, atol=1e-9)


def test_se2_compose_inverse() -> None:
    a = Pose2D(1.0, 2.0, 0.7)
    b = Pose2D(-0.5, 0.3, -2.0)
    ident = convert.compose(a, convert.inverse(a))
    assert ident.x == pytest.approx(0.0, abs=1e-12) and ident.yaw == pytest.approx(0.0, abs=1e-12)
    c = convert.compose(a, b)
    back = convert.compose(convert.inverse(a), c)
    assert (back.x, back.y, back.yaw) == pytest.approx((b.x, b.y, b.yaw))


def test_colour_encodings() -> None:
    rgb = np.zeros((2, 3, 3), np.uint8)
    rgb[0, 0] = (255, 10, 0)
    for enc in ("rgb8", "bgr8"):
        msg = convert.rgb_to_image(rgb, encoding=enc)
        assert msg.encoding == enc
        assert np.array_equal(convert.image_to_rgb(msg), rgb)
    bgr_msg = convert.rgb_to_image(rgb, encoding="bgr8")
    assert bytes(bgr_msg.data)[:3] == bytes((0, 10, 255))
    # padded rows (step > width*3) and rgba8 are read too
    msg = Image(height=2, width=3, encoding="rgba8", step=16)
    buf = np.zeros((2, 16), np.uint8)
    buf[0, :4] = (1, 2, 3, 255)
    msg.data = buf.tobytes()
    out = convert.image_to_rgb(msg)
    assert out.shape == (2, 3, 3) and tuple(out[0, 0]) == (1, 2, 3)
    with pytest.raises(convert.RosConversionError, match="unsupported colour encoding"):
        convert.image_to_rgb(Image(height=1, width=1, encoding="yuv422", step=2, data=b"\0\0"))


def test_depth_encodings() -> None:
    depth = np.array([[1.5, np.inf], [0.25, 10.0]], np.float32)
    back = convert.image_to_depth(convert.depth_to_image(depth, encoding="32FC1"))
    assert np.array_equal(back, depth)
    mm = convert.depth_to_image(depth, encoding="16UC1")
    assert mm.encoding == "16UC1"
    assert np.frombuffer(bytes(mm.data), "<u2").tolist() == [1500, 0, 250, 10000]
    back = convert.image_to_depth(mm)
    assert back[0, 0] == pytest.approx(1.5) and math.isinf(back[0, 1]) and back[1, 0] == pytest.approx(0.25)
    # big-endian 32FC1 from a foreign driver
    msg = Image(height=1, width=2, encoding="32FC1", is_bigendian=1, step=8)
    msg.data = np.array([2.0, 0.0], ">f4").tobytes()
    out = convert.image_to_depth(msg)
    assert out[0, 0] == 2.0 and math.isinf(out[0, 1])
    with pytest.raises(convert.RosConversionError, match="32FC1 metres or 16UC1"):
        convert.image_to_depth(Image(height=1, width=1, encoding="rgb8", step=3, data=b"abc"))


def test_segmentation_and_camera_info() -> None:
    seg = np.array([[-1, 3], [7, 2**20]], np.int32)
    assert np.array_equal(convert.image_to_segmentation(convert.segmentation_to_image(seg)), seg)
    info = convert.camera_info_msg((200.0, 201.0, 159.5, 119.5), 320, 240)
    assert convert.camera_info_intrinsics(info) == (200.0, 201.0, 159.5, 119.5)
    assert convert.scale_intrinsics((200.0, 200.0, 159.5, 119.5), 3.0, 3.0) == pytest.approx((600, 600, 479.5, 359.5))


def test_laser_scan_round_trip_and_invalid_ranges() -> None:
    ranges = np.array([1.0, np.inf, 0.01, 5.0], np.float32)
    scan = LaserScan(-math.pi, math.pi / 2, ranges, 12.0, Pose2D(1, 2, 0), 4.5)
    msg = convert.scan_to_msg(scan, range_min=0.05)
    assert msg.angle_max == pytest.approx(-math.pi + 3 * math.pi / 2)
    back = convert.scan_from_msg(msg, Pose2D(1, 2, 0))
    # 0.01 m is below range_min: no return (REP 117)
    assert back.ranges[0] == 1.0 and math.isinf(back.ranges[1]) and math.isinf(back.ranges[2]) and back.ranges[3] == 5
    assert back.stamp == pytest.approx(4.5) and back.range_max == 12.0


def test_stamps() -> None:
    s = convert.sec_to_stamp(12.000000001)
    assert (s.sec, s.nanosec) == (12, 1)
    assert convert.stamp_to_sec(convert.sec_to_stamp(3.5)) == 3.5
    with pytest.raises(convert.RosConversionError):
        convert.sec_to_stamp(-1.0)


# -- parameters and errors --------------------------------------------------------------------
def test_parameter_defaults_and_validation() -> None:
    ensure_init()
    robot = RosRobot(node_name="test_params", parameters={"yaw_tolerance": 0.2})
    try:
        assert robot.p["map_topic"] == "/map" and robot.p["odom_topic"] == "/odom"
        assert robot.p["goal_topic"] == "/goal_pose" and robot.p["cmd_vel_topic"] == "/cmd_vel"
        assert robot.p["yaw_tolerance"] == 0.2
        assert robot.node.get_parameter("rotate_tolerance").value == PARAMETERS["rotate_tolerance"][0]
        desc = robot.node.describe_parameter("map_pose_topic").description
        assert "slam_toolbox" in desc
    finally:
        robot.shutdown()
    with pytest.raises(ValueError, match="unknown RosRobot parameter"):
        RosRobot(node_name="test_bad", parameters={"map_topc": "/x"})
    with pytest.raises(ValueError, match="speech_mode"):
        RosRobot(node_name="test_bad2", parameters={"speech_mode": "telepathy"})


def test_private_domain_id_range() -> None:
    ids = {private_domain_id(s) for s in range(0, 1000, 7)}
    assert min(ids) >= 1 and max(ids) <= 101


def test_topic_timeout_names_missing_topics() -> None:
    ensure_init()
    robot = RosRobot(node_name="test_timeout", parameters={"map_topic": "/nobody/map", "scan_topic": "/nobody/scan"})
    try:
        with pytest.raises(RosTopicTimeout) as err:
            robot.wait_for_topics(timeout=0.3, topics=["map_topic", "/nobody/scan"])
        assert err.value.missing == ["/nobody/map", "/nobody/scan"]
        text = str(err.value)
        assert "/nobody/map (no publisher)" in text and "0.3 s" in text
        with pytest.raises(ValueError, match="not a topic"):
            robot.wait_for_topics(timeout=0.1, topics=["/not/subscribed"])
    finally:
        robot.shutdown()


# -- in-process topics ------------------------------------------------------------------------
def _spin_until(robot: RosRobot, cond, wall: float = 5.0) -> bool:  # type: ignore[no-untyped-def]
    t0 = time.monotonic()
    while time.monotonic() - t0 < wall:
        if cond():
            return True
        robot.spin_once(0.05)
    return bool(cond())


def test_cached_map_pose_and_fused_pose() -> None:
    ensure_init()
    ns = f"/t{private_domain_id()}"
    robot = RosRobot(node_name="test_cache", parameters={
        "map_topic": f"{ns}/map", "odom_topic": f"{ns}/odom", "map_pose_topic": f"{ns}/pose"})
    src = rclpy.create_node("test_source")
    try:
        map_pub = src.create_publisher(GridMsg, f"{ns}/map", _qos("latched"))
        odom_pub = src.create_publisher(Odometry, f"{ns}/odom", _qos("default"))
        pose_pub = src.create_publisher(PoseWithCovarianceStamped, f"{ns}/pose", _qos("default"))
        grid = np.zeros((5, 6), np.int8)
        grid[4, :] = 100
        map_pub.publish(convert.occupancy_to_msg(OccupancyGrid(grid, 0.1, (2.0, 3.0), 1.0)))

        def odom(t: float, p: Pose2D) -> Odometry:
            m = Odometry()
            m.header.stamp = convert.sec_to_stamp(t)
            m.pose.pose = convert.pose2d_to_pose(p)
            return m

        # odometry drifted: at t=1 odom says (1, 0, 0) while SLAM says the robot is at (5, 5, pi/2)
        odom_pub.publish(odom(1.0, Pose2D(1.0, 0.0, 0.0)))
        assert _spin_until(robot, lambda: robot.has("odom_topic") and robot.has("map_topic"))
        assert robot.pose() == Pose2D(1.0, 0.0, 0.0)  # no map pose yet: odometry as is
        mp = PoseWithCovarianceStamped()
        mp.header.stamp = convert.sec_to_stamp(1.0)
        mp.pose.pose = convert.pose2d_to_pose(Pose2D(5.0, 5.0, math.pi / 2))
        pose_pub.publish(mp)
        assert _spin_until(robot, lambda: robot.has("map_pose_topic"))
        # then odometry moves 1 m forward: in the map that is 1 m North
        odom_pub.publish(odom(2.0, Pose2D(2.0, 0.0, 0.0)))
        assert _spin_until(robot, lambda: abs(robot.pose().y - 6.0) < 1e-6)
        p = robot.pose()
        assert (p.x, p.y, p.yaw) == pytest.approx((5.0, 6.0, math.pi / 2))
        occ = robot.occupancy()
        assert occ.shape == (5, 6) and occ.origin == pytest.approx((2.0, 3.0))
        assert occ.occupied_mask()[4].all() and not occ.occupied_mask()[0].any()
    finally:
        src.destroy_node()
        robot.shutdown()
