"""The pybullet robot served over ROS 2: the same topics a real robot with slam_toolbox and Nav2 has.

:class:`SimBridge` wraps a :class:`reasonnav.sim.robot.SimRobot` and a node: each :meth:`SimBridge.step`
takes the commands that arrived (goal, cmd_vel, head, speech, buttons, capture requests), advances
the simulator and publishes its state with simulated-time stamps, plus /clock so an agent can run
with ``use_sim_time``. Topic names are the defaults of :data:`reasonnav.ros.robot.PARAMETERS`,
so a :class:`~reasonnav.ros.robot.RosRobot` with default parameters talks to it directly.

Run it: ``reasonnav sim --ros --world hospital`` or ``python -m reasonnav.ros.sim_node --world small``.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from reasonnav.ros import convert
from reasonnav.ros.robot import PARAMETERS, _qos
from reasonnav.types import NavState, Pose2D

# action_msgs/GoalStatus codes
_EXECUTING, _SUCCEEDED, _CANCELED, _ABORTED = 2, 4, 5, 6
_CODES = {NavState.SUCCEEDED: _SUCCEEDED, NavState.FAILED: _ABORTED, NavState.CANCELED: _CANCELED}


@dataclass
class BridgeConfig:
    """Publishing rates and frames of the bridge.

    Attributes:
        map_period: seconds of sim time between /map messages (slam_toolbox's default is 5 s; 1 s
            keeps a fast agent's frontiers fresh).
        scan_period: seconds between /scan messages at most (a new scan is published when the
            simulator made one).
        joint_period: seconds between /joint_states messages.
        status_period: seconds between repeated navigator status messages.
        cmd_vel_timeout: a Twist older than this (sim seconds) is treated as zero, like a base driver.
        goal_tolerance: metres, the xy tolerance the simulated navigator is given (Nav2's goal checker).
        goal_twist_guard: sim seconds after a goal during which moving Twists are ignored (they were
            most likely sent before the goal; DDS does not order messages across topics).
        odom_frame: frame of /odom (the sim's odometry is already the map-frame estimate).
        base_frame: child frame of /odom.
        camera_frame: frame of the images.
        laser_frame: frame of /scan.
    """

    map_period: float = 1.0
    scan_period: float = 0.1
    joint_period: float = 0.05
    status_period: float = 1.0
    cmd_vel_timeout: float = 0.5
    goal_tolerance: float = 0.25
    goal_twist_guard: float = 0.3
    odom_frame: str = "map"
    base_frame: str = "base_link"
    camera_frame: str = "camera_color_optical_frame"
    laser_frame: str = "base_laser"


def _topic(name: str) -> str:
    return str(PARAMETERS[name][0])


class SimBridge:
    """Publishes a SimRobot's sensors and state on ROS 2 topics and executes commands from them.

    Args:
        sim_robot: the simulated robot (the Robot protocol plus, optionally, ``set_velocity``).
        node: an rclpy node the bridge creates its publishers, subscribers and service on.
        config: rates and frames.
    """

    def __init__(self, sim_robot: Any, node: Any, config: BridgeConfig | None = None) -> None:
        from action_msgs.msg import GoalStatusArray
        from action_msgs.srv import CancelGoal
        from geometry_msgs.msg import PoseStamped, Twist
        from nav_msgs.msg import OccupancyGrid as GridMsg
        from nav_msgs.msg import Odometry, Path
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import CameraInfo, Image, JointState, LaserScan
        from std_msgs.msg import Bool, Float32, Int32, String

        self.sim = sim_robot
        self.node = node
        self.cfg = config or BridgeConfig()
        d, lat = _qos("default"), _qos("latched")
        pub = node.create_publisher
        self.pub_clock = pub(Clock, "/clock", _qos("default"))
        self.pub_map = pub(GridMsg, _topic("map_topic"), lat)
        self.pub_odom = pub(Odometry, _topic("odom_topic"), d)
        self.pub_scan = pub(LaserScan, _topic("scan_topic"), d)
        self.pub_floor = pub(Int32, _topic("floor_topic"), lat)
        self.pub_cam = {
            "low": (pub(Image, _topic("rgb_topic"), d), pub(Image, _topic("depth_topic"), d),
                    pub(CameraInfo, _topic("camera_info_topic"), d), pub(PoseStamped, _topic("camera_pose_topic"), d),
                    pub(Image, _topic("segmentation_topic"), d)),
            "full": (pub(Image, _topic("full_image_topic"), d), pub(Image, _topic("full_depth_topic"), d),
                     pub(CameraInfo, _topic("full_camera_info_topic"), d),
                     pub(PoseStamped, _topic("full_camera_pose_topic"), d), None),
        }
        self.pub_joints = pub(JointState, _topic("joint_states_topic"), d)
        self.pub_heard = pub(String, _topic("heard_topic"), d)
        self.pub_speaking = pub(Bool, _topic("speaking_topic"), d)
        self.pub_button = pub(String, _topic("button_result_topic"), d)
        self.pub_status = pub(GoalStatusArray, _topic("nav_status_topic"), d)
        self.pub_plan = pub(Path, _topic("plan_topic"), d)
        sub = node.create_subscription
        sub(PoseStamped, _topic("goal_topic"), self._on_goal, d)
        sub(Twist, _topic("cmd_vel_topic"), self._on_twist, d)
        sub(JointState, _topic("pan_tilt_command_topic"), self._on_head, d)
        sub(String, _topic("say_topic"), self._on_say, d)
        sub(Float32, _topic("listen_topic"), self._on_listen, d)
        sub(String, _topic("button_topic"), self._on_press, d)
        sub(String, _topic("capture_topic"), self._on_capture, d)
        node.create_service(CancelGoal, _topic("nav_cancel_service"), self._on_cancel)
        self.pan_joint, self.tilt_joint = _topic("pan_joint"), _topic("tilt_joint")
        # SimRobot.drive(vx, vy, wz) holds a body-frame velocity until cancel() or a new goal
        self._set_velocity: Callable[[float, float, float], None] | None = (
            getattr(sim_robot, "set_velocity", None) or getattr(sim_robot, "drive", None))
        self._twist: tuple[float, float, float, float] | None = None  # vx, vy, wz, received at (sim s)
        self._twist_active = False
        self._goal_time = -math.inf
        self._goals: deque[tuple[bytes, float, int]] = deque(maxlen=8)  # id, stamp, status
        self._status_dirty = False
        self._last = {"map": -math.inf, "scan": -math.inf, "joints": -math.inf, "status": -math.inf,
                      "speaking": -math.inf, "floor": -math.inf}
        self._last_cam_stamp = -math.inf
        self._last_scan_stamp = -math.inf
        self._last_floor: int | None = None
        self._last_speaking: bool | None = None
        self._listening = False
        self._captures = 0
        self._nav_origin = "none"  # "goal" when the current base motion came from /goal_pose
        self.counts: dict[str, int] = {}

    # -- incoming commands (callbacks; run inside the node's executor) ---------------------
    def _on_goal(self, msg: Any) -> None:
        goal = convert.pose_to_pose2d(msg.pose)
        # a goal supersedes earlier velocity commands (a stale stop must not cancel it)
        self._twist, self._twist_active = None, False
        self._goal_time = self.sim.clock()
        self._mark_current(_CANCELED)
        self.sim.navigate_to(goal, tolerance=self.cfg.goal_tolerance)
        self._nav_origin = "goal"
        self._goals.append((convert.new_goal_uuid(), self.sim.clock(), _EXECUTING))
        self._status_dirty = True
        self._count("goal")

    def _on_cancel(self, request: Any, response: Any) -> Any:
        from action_msgs.msg import GoalInfo

        if self._goals and self._goals[-1][2] == _EXECUTING:
            gid, stamp, _ = self._goals[-1]
            self.sim.cancel()
            self._mark_current(_CANCELED)
            info = GoalInfo()
            info.goal_id.uuid = list(gid)
            info.stamp = convert.sec_to_stamp(stamp)
            response.goals_canceling = [info]
        response.return_code = 0  # ERROR_NONE
        self._count("cancel")
        return response

    def _on_twist(self, msg: Any) -> None:
        moving = any(abs(v) > 1e-6 for v in (msg.linear.x, msg.linear.y, msg.angular.z))
        if moving and self.sim.clock() - self._goal_time < self.cfg.goal_twist_guard:
            # DDS orders messages per topic only: a turn command sent just before a goal may land after it
            self._count("cmd_vel_ignored")
            return
        self._twist = (float(msg.linear.x), float(msg.linear.y), float(msg.angular.z), self.sim.clock())
        self._count("cmd_vel")

    def _on_head(self, msg: Any) -> None:
        names = list(msg.name)
        pan, tilt = self.sim.pan_tilt()
        if self.pan_joint in names:
            pan = float(msg.position[names.index(self.pan_joint)])
        if self.tilt_joint in names:
            tilt = float(msg.position[names.index(self.tilt_joint)])
        self.sim.set_pan_tilt(pan, tilt)
        self._count("pan_tilt")

    def _on_say(self, msg: Any) -> None:
        self.sim.say(str(msg.data))
        self._count("say")

    def _on_listen(self, msg: Any) -> None:
        self.sim.listen(float(msg.data))
        self._listening = True
        self._count("listen")

    def _on_press(self, msg: Any) -> None:
        from std_msgs.msg import String

        target = str(msg.data)
        pressed = bool(self.sim.press(target))
        self.pub_button.publish(String(data=json.dumps({"target": target, "pressed": pressed})))
        self._count("press")

    def _on_capture(self, msg: Any) -> None:
        frame = self.sim.camera_frame(full_resolution=True)
        if frame is not None:
            self._publish_frame("full", frame)
            self._captures += 1
        self._count("capture")

    def _count(self, key: str) -> None:
        self.counts[key] = self.counts.get(key, 0) + 1

    # -- navigator status -----------------------------------------------------------------
    def _mark_current(self, code: int) -> None:
        if self._goals and self._goals[-1][2] == _EXECUTING:
            gid, stamp, _ = self._goals[-1]
            self._goals[-1] = (gid, stamp, code)
            self._status_dirty = True

    def _publish_status(self, now: float) -> None:
        from action_msgs.msg import GoalStatus, GoalStatusArray

        arr = GoalStatusArray()
        for gid, stamp, code in self._goals:
            st = GoalStatus()
            st.goal_info.goal_id.uuid = list(gid)
            st.goal_info.stamp = convert.sec_to_stamp(stamp)
            st.status = code
            arr.status_list.append(st)
        self.pub_status.publish(arr)
        self._last["status"] = now
        self._status_dirty = False

    # -- the step ---------------------------------------------------------------------------
    def _apply_twist(self, now: float) -> None:
        tw = self._twist
        fresh = tw is not None and now - tw[3] <= self.cfg.cmd_vel_timeout
        moving = fresh and any(abs(v) > 1e-6 for v in tw[:3])  # type: ignore[index]
        if not moving:
            if self._twist_active:
                self._drive(0.0, 0.0, 0.0)
                self._twist_active = False
            if tw is not None and not fresh:
                self._twist = None
            return
        assert tw is not None
        if not self._twist_active:
            # a velocity command pre-empts navigation, as a Twist mux does on a real base
            if self._goals and self._goals[-1][2] == _EXECUTING:
                self.sim.cancel()
                self._mark_current(_CANCELED)
            self._twist_active = True
        self._drive(tw[0], tw[1], tw[2])

    def _drive(self, vx: float, vy: float, wz: float) -> None:
        if self._set_velocity is None:
            raise RuntimeError(
                "the simulated robot has no drive(vx, vy, wz) / set_velocity(vx, vy, wz): /cmd_vel cannot drive it"
            )
        self._set_velocity(vx, vy, wz)

    def step(self, dt: float) -> None:
        """Take incoming commands, advance the simulator by ``dt`` seconds and publish its state."""
        self._apply_twist(self.sim.clock())
        self.sim.spin_once(dt)
        self.publish_state()

    def publish_state(self, force: bool = False) -> None:
        """Publish /clock and everything that changed or is due (``force``: everything now)."""
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import Bool, Int32, String

        now = float(self.sim.clock())
        clk = Clock()
        clk.clock = convert.sec_to_stamp(now)
        self.pub_clock.publish(clk)
        pose = self.sim.pose()
        self._publish_odom(pose, now)
        if force or now - self._last["joints"] >= self.cfg.joint_period:
            self._publish_joints(now)
        scan = self.sim.scan()
        if scan is not None and scan.stamp > self._last_scan_stamp and (
                force or now - self._last["scan"] >= self.cfg.scan_period - 1e-9):
            self.pub_scan.publish(convert.scan_to_msg(scan, self.cfg.laser_frame))
            self._last_scan_stamp, self._last["scan"] = scan.stamp, now
        if force or now - self._last["map"] >= self.cfg.map_period:
            self.pub_map.publish(convert.occupancy_to_msg(self.sim.occupancy(), "map", now))
            self._last["map"] = now
        frame = self.sim.camera_frame()
        if frame is not None and frame.stamp > self._last_cam_stamp:
            self._publish_frame("low", frame)
            self._last_cam_stamp = frame.stamp
        floor = int(self.sim.floor())
        if floor != self._last_floor or force or now - self._last["floor"] >= self.cfg.map_period:
            self.pub_floor.publish(Int32(data=floor))
            self._last_floor, self._last["floor"] = floor, now
        speaking = bool(self.sim.speaking())
        if speaking != self._last_speaking or now - self._last["speaking"] >= 0.5:
            self.pub_speaking.publish(Bool(data=speaking))
            self._last_speaking, self._last["speaking"] = speaking, now
        if self._listening:
            text = self.sim.heard()
            if text is not None:
                self._listening = False
                if text.strip():
                    self.pub_heard.publish(String(data=text))
        self._update_nav(now)

    def _update_nav(self, now: float) -> None:
        from nav_msgs.msg import Path

        if self._goals and self._goals[-1][2] == _EXECUTING:
            status = self.sim.navigation_status()
            if status.done:
                self._mark_current(_CODES[status.state])
            elif status.path and (self._status_dirty or now - self._last["status"] >= self.cfg.status_period):
                path = Path()
                path.header.frame_id = "map"
                path.header.stamp = convert.sec_to_stamp(now)
                path.poses = [convert.pose2d_to_pose_stamped(Pose2D(x, y), "map", now) for x, y in status.path]
                self.pub_plan.publish(path)
        if self._goals and (self._status_dirty or now - self._last["status"] >= self.cfg.status_period):
            self._publish_status(now)

    def _publish_odom(self, pose: Pose2D, now: float) -> None:
        from nav_msgs.msg import Odometry

        msg = Odometry()
        msg.header.frame_id = self.cfg.odom_frame
        msg.header.stamp = convert.sec_to_stamp(now)
        msg.child_frame_id = self.cfg.base_frame
        msg.pose.pose = convert.pose2d_to_pose(pose)
        vel = getattr(self.sim, "velocity", None)
        if callable(vel):
            vx, vy, wz = vel()
            msg.twist.twist.linear.x, msg.twist.twist.linear.y, msg.twist.twist.angular.z = vx, vy, wz
        self.pub_odom.publish(msg)

    def _publish_joints(self, now: float) -> None:
        from sensor_msgs.msg import JointState

        pan, tilt = self.sim.pan_tilt()
        msg = JointState()
        msg.header.stamp = convert.sec_to_stamp(now)
        msg.name = [self.pan_joint, self.tilt_joint]
        msg.position = [float(pan), float(tilt)]
        self.pub_joints.publish(msg)
        self._last["joints"] = now

    def _publish_frame(self, stream: str, frame: Any) -> None:
        from geometry_msgs.msg import PoseStamped

        rgb_pub, depth_pub, info_pub, pose_pub, seg_pub = self.pub_cam[stream]
        f, stamp = self.cfg.camera_frame, float(frame.stamp)
        info_pub.publish(convert.camera_info_msg(frame.intrinsics, frame.width, frame.height, f, stamp))
        pose = PoseStamped()
        pose.header.frame_id = "map"
        pose.header.stamp = convert.sec_to_stamp(stamp)
        pose.pose = convert.matrix_to_pose(np.asarray(frame.world_T_cam))
        pose_pub.publish(pose)
        depth_pub.publish(convert.depth_to_image(frame.depth, f, stamp))
        if seg_pub is not None and frame.segmentation is not None:
            seg_pub.publish(convert.segmentation_to_image(frame.segmentation, f, stamp))
        rgb_pub.publish(convert.rgb_to_image(frame.rgb, f, stamp))  # last: RosRobot keys frames on rgb
        self._count(f"frame_{stream}")


def run_sim_node(world: str = "small", seed: int = 0, rate: float = 20.0, real_time_factor: float = 1.0,
                 duration: float | None = None, camera_rate: float | None = None,
                 on_ready: Callable[[], None] | None = None, ros_args: list[str] | None = None) -> dict[str, Any]:
    """Serve a simulated robot over ROS 2 until Ctrl-C, SIGTERM or ``duration`` seconds of sim time.

    Args:
        world: built-in world name or floor-plan file.
        seed: simulator seed.
        rate: simulator steps per simulated second (each step publishes /clock and /odom).
        real_time_factor: 1.0 paces sim time to wall time; 2.0 runs twice as fast; 0 as fast as possible.
        duration: stop after this many simulated seconds (None: run until interrupted).
        camera_rate: override of the simulator's camera frames per simulated second.
        on_ready: called once the first state has been published.
        ros_args: ROS command-line arguments for ``rclpy.init``.

    Returns:
        Figures of the run: sim_time, wall_time, steps, and counts of commands and frames.
    """
    if not rate > 0:
        raise ValueError(f"rate must be > 0 steps per second, got {rate}")
    if real_time_factor < 0:
        raise ValueError(f"real_time_factor must be >= 0, got {real_time_factor}")
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from reasonnav.ros.env import ensure_init
    from reasonnav.sim.floorplan import load_floorplan
    from reasonnav.sim.robot import SimConfig, SimRobot

    plan = load_floorplan(world)
    # A stand-in for a real robot's camera topics, where a box detector (HOG, OWL-ViT) runs on the
    # image: the 320x240 stream, not the embedded pipeline's 160x120.
    cfg = SimConfig(camera_width=320, camera_height=240)
    if camera_rate is not None:
        cfg.camera_rate = float(camera_rate)
    sim = SimRobot(plan, cfg, seed=seed)
    ensure_init(ros_args)
    node = rclpy.create_node("reasonnav_sim")
    bridge = SimBridge(sim, node)
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    stop = {"flag": False}

    def _stop(signum: int, _frame: Any) -> None:
        stop["flag"] = True

    old = {s: signal.signal(s, _stop) for s in (signal.SIGINT, signal.SIGTERM)}
    dt = 1.0 / rate
    wall0 = time.monotonic()
    t0 = float(sim.clock())
    steps = 0
    try:
        bridge.publish_state(force=True)
        if on_ready is not None:
            on_ready()
        while not stop["flag"] and (duration is None or sim.clock() - t0 < duration):
            # drain incoming commands without blocking (every callback bumps a count)
            for _ in range(50):
                before = bridge.counts.copy()
                executor.spin_once(timeout_sec=0.0)
                if bridge.counts == before:
                    break
            bridge.step(dt)
            steps += 1
            if real_time_factor > 0:
                ahead = (sim.clock() - t0) / real_time_factor - (time.monotonic() - wall0)
                if ahead > 0:
                    # keep serving callbacks while we wait for wall time to catch up
                    executor.spin_once(timeout_sec=min(ahead, dt))
                    ahead = (sim.clock() - t0) / real_time_factor - (time.monotonic() - wall0)
                    if ahead > 0:
                        time.sleep(ahead)
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        try:
            sim.cancel()
        except Exception:  # noqa: BLE001 - best effort on the way out
            pass
        executor.remove_node(node)
        node.destroy_node()
        close = getattr(sim, "close", None)
        if callable(close):
            close()
    return {"sim_time": float(sim.clock()) - t0, "wall_time": time.monotonic() - wall0, "steps": steps,
            **bridge.counts}


def build_sim_parser() -> argparse.ArgumentParser:
    """Argument parser of ``reasonnav sim --ros``."""
    p = argparse.ArgumentParser(
        prog="reasonnav sim",
        description="Serve the pybullet robot over ROS 2 topics (/map /odom /scan camera /clock ...), "
                    "accepting /goal_pose, /cmd_vel, head, speech and button commands. Connect an agent with "
                    "`reasonnav ros --use-sim-time`. Extra ROS arguments go after --ros-args.",
    )
    p.add_argument("--ros", action="store_true", help="serve over ROS 2 (the only mode of this command)")
    p.add_argument("--world", default="small", help="built-in world name or floor-plan file (default: small)")
    p.add_argument("--seed", type=int, default=0, help="simulator seed (default: 0)")
    p.add_argument("--rate", type=float, default=20.0, help="simulator steps per simulated second (default: 20)")
    p.add_argument("--real-time-factor", type=float, default=1.0,
                   help="simulated seconds per wall second; 0 runs as fast as possible (default: 1)")
    p.add_argument("--duration", type=float, default=None, help="stop after this many simulated seconds")
    p.add_argument("--camera-rate", type=float, default=None, help="camera frames per simulated second")
    p.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID to use (default: the environment's)")
    p.add_argument("--localhost", action="store_true",
                   help="restrict DDS discovery to this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST)")
    return p


def _split_ros_args(argv: list[str]) -> tuple[list[str], list[str] | None]:
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        return argv[:i], ["reasonnav", *argv[i:]]
    return argv, None


def main_sim(argv: list[str] | None = None) -> int:
    """Entry point of ``reasonnav sim --ros``; prints ``ready`` once topics are up and a summary at exit."""
    import os

    own, ros_args = _split_ros_args(list(sys.argv[1:] if argv is None else argv))
    args = build_sim_parser().parse_args(own)
    if args.domain_id is not None or args.localhost:
        from reasonnav.ros.env import isolate_ros_graph

        if args.localhost:
            isolate_ros_graph(args.domain_id if args.domain_id is not None else int(os.environ.get("ROS_DOMAIN_ID", 0)))
        else:
            os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)

    def ready() -> None:
        print(f"ready: world={args.world} domain={os.environ.get('ROS_DOMAIN_ID', '0')}", flush=True)

    result = run_sim_node(args.world, args.seed, args.rate, args.real_time_factor, args.duration, args.camera_rate,
                          on_ready=ready, ros_args=ros_args)
    print("sim node stopped: " + json.dumps({k: (round(v, 2) if isinstance(v, float) else v)
                                             for k, v in result.items()}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main_sim())
