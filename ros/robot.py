"""RosRobot: the :class:`reasonnav.robot.Robot` protocol over ROS 2 topics (common_interfaces only).

One rclpy node, owned by the robot object, subscribes to what slam_toolbox, Nav2 and the robot's
drivers publish and caches the latest message of each topic under a lock (the py_trees_ros
pattern). Nothing spins in the background: :meth:`RosRobot.spin_once` runs the executor for
``dt`` seconds of the node's clock (ROS time, so ``use_sim_time`` is honoured), and the small
closed-loop controllers (in-place turns, goal completion) step there, on every new pose.

Topics (defaults; every name is a ROS parameter, see :data:`PARAMETERS` and ``docs/ros.md``):

==========================  ==========================================  ===========
topic                       type                                        direction
==========================  ==========================================  ===========
/map                        nav_msgs/OccupancyGrid (transient local)    in
/odom                       nav_msgs/Odometry                           in
(map_pose_topic, optional)  geometry_msgs/PoseWithCovarianceStamped     in
/scan                       sensor_msgs/LaserScan                       in
/camera/color/image_raw     sensor_msgs/Image rgb8 | bgr8               in
/camera/depth/image_raw     sensor_msgs/Image 32FC1 m | 16UC1 mm        in
/camera/color/camera_info   sensor_msgs/CameraInfo                      in
/camera/pose (optional)     geometry_msgs/PoseStamped (optical, map)    in
/camera/segmentation (opt)  sensor_msgs/Image 32SC1 (simulator only)    in
/camera/full/*  (optional)  full-resolution image / depth / info / pose in
/camera/capture             std_msgs/String (full-frame request)        out
/goal_pose                  geometry_msgs/PoseStamped                   out
/navigate_to_pose/...       action_msgs/GoalStatusArray, CancelGoal     in / srv
/plan                       nav_msgs/Path                               in
/cmd_vel                    geometry_msgs/Twist                         out
/pan_tilt/command           sensor_msgs/JointState                      out
/joint_states               sensor_msgs/JointState                      in
/speech/say, /speech/heard  std_msgs/String                             out / in
/speech/listen              std_msgs/Float32 (seconds)                  out
/speech/speaking            std_msgs/Bool                               in
/buttons/press              std_msgs/String                             out
/buttons/result             std_msgs/String (JSON)                      in
/floor                      std_msgs/Int32                              in
/reasonnav/landmarks        visualization_msgs/MarkerArray              out
/reasonnav/map_image        sensor_msgs/Image rgb8                      out
/reasonnav/tree_status      std_msgs/String                             out
==========================  ==========================================  ===========
"""

from __future__ import annotations

import json
import math
import threading
import time
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from reasonnav.perception.landmarks import MARKER_COLORS
from reasonnav.ros import convert
from reasonnav.ros.env import ensure_init
from reasonnav.types import CameraFrame, LaserScan, NavState, NavStatus, OccupancyGrid, Pose2D, wrap_angle

#: Every ROS parameter of the bridge: name -> (default, description). Declared on the node, so
#: ``--ros-args -p name:=value`` or a params YAML overrides them. docs/ros.md renders this table.
PARAMETERS: dict[str, tuple[Any, str]] = {
    # frames
    "map_frame": ("map", "frame of goals and of the map-frame pose"),
    # state in
    "map_topic": ("/map", "nav_msgs/OccupancyGrid from SLAM (slam_toolbox), transient-local QoS"),
    "odom_topic": ("/odom", "nav_msgs/Odometry; taken as the map-frame pose when map_pose_topic is empty"),
    "map_pose_topic": ("", "geometry_msgs/PoseWithCovarianceStamped map-frame pose (slam_toolbox /pose, AMCL "
                           "/amcl_pose); when set, pose = map_pose * odom(stamp)^-1 * odom(now), like tf's map->odom"),
    "scan_topic": ("/scan", "sensor_msgs/LaserScan"),
    "floor_topic": ("/floor", "std_msgs/Int32: the floor the robot is on"),
    "initial_floor": (0, "floor() before any /floor message"),
    # camera
    "rgb_topic": ("/camera/color/image_raw", "sensor_msgs/Image rgb8/bgr8 (detection stream)"),
    "depth_topic": ("/camera/depth/image_raw", "sensor_msgs/Image 32FC1 metres or 16UC1 millimetres, aligned to rgb"),
    "camera_info_topic": ("/camera/color/camera_info", "sensor_msgs/CameraInfo of the rgb stream"),
    "camera_pose_topic": ("/camera/pose", "geometry_msgs/PoseStamped: optical-frame pose in the map frame, same "
                                          "stamp as the image; empty or silent: use the pan-tilt kinematic model"),
    "segmentation_topic": ("/camera/segmentation", "sensor_msgs/Image 32SC1 body ids (simulator only; optional)"),
    "full_image_topic": ("/camera/full/image", "full-resolution rgb for reading text; empty: use the rgb stream"),
    "full_depth_topic": ("/camera/full/depth", "full-resolution depth"),
    "full_camera_info_topic": ("/camera/full/camera_info", "full-resolution camera info"),
    "full_camera_pose_topic": ("/camera/full/pose", "full-resolution camera pose"),
    "capture_topic": ("/camera/capture", "std_msgs/String request for one full-resolution frame; empty: none"),
    "capture_timeout": (3.0, "wall seconds to wait for a requested full-resolution frame"),
    "sync_slop": (0.05, "seconds: largest stamp difference between rgb, depth and camera pose of one frame"),
    "image_qos": ("reliable", "'reliable' or 'best_effort' for the camera topics (best effort drops "
                              "fragments of large images; use it only for best-effort publishers)"),
    "camera_mount_xyz": ([0.0, 0.0, 1.2], "pan-tilt head position in the base frame, metres (kinematic model)"),
    "tilt_up_positive": (True, "kinematic model: positive tilt looks up"),
    # base
    "goal_topic": ("/goal_pose", "geometry_msgs/PoseStamped goal (Nav2 bt_navigator accepts it)"),
    "nav_status_topic": ("/navigate_to_pose/_action/status", "action_msgs/GoalStatusArray of Nav2's "
                                                             "NavigateToPose; empty: judge by pose only"),
    "nav_cancel_service": ("/navigate_to_pose/_action/cancel_goal", "action_msgs/srv/CancelGoal used by cancel()"),
    "plan_topic": ("/plan", "nav_msgs/Path: the navigator's current plan (NavStatus.path)"),
    "cmd_vel_topic": ("/cmd_vel", "geometry_msgs/Twist for in-place turns and stopping"),
    "yaw_tolerance": (0.35, "rad: goal heading tolerance for SUCCEEDED"),
    "settle_time": (2.0, "s: within the xy tolerance and stationary this long counts as SUCCEEDED"),
    "stall_time": (20.0, "s: no progress for this long while navigating is FAILED 'stuck'"),
    "stall_distance": (0.05, "m: movement that counts as progress"),
    "stall_angle": (0.1, "rad: turning that counts as progress"),
    "nav_timeout": (60.0, "s: base navigation timeout ..."),
    "nav_timeout_per_metre": (10.0, "s/m: ... plus this per metre of straight-line distance"),
    "rotate_max_speed": (0.8, "rad/s: in-place turn speed limit"),
    "rotate_min_speed": (0.15, "rad/s: in-place turn minimum speed (overcomes static friction)"),
    "rotate_gain": (1.5, "1/s: proportional gain of the in-place turn controller"),
    "rotate_tolerance": (0.05, "rad: in-place turn done within this"),
    "rotate_timeout_factor": (4.0, "in-place turn timeout = factor * |angle| / rotate_max_speed + 5 s"),
    # head
    "pan_tilt_command_topic": ("/pan_tilt/command", "sensor_msgs/JointState position command"),
    "joint_states_topic": ("/joint_states", "sensor_msgs/JointState with the pan and tilt joints"),
    "pan_joint": ("pan_joint", "name of the pan joint"),
    "tilt_joint": ("tilt_joint", "name of the tilt joint"),
    "pan_tilt_open_loop_time": (1.5, "s: with no joint states, a head command counts as reached after this"),
    # people and buttons
    "speech_mode": ("topic", "'topic' (say/heard topics) or 'local' (reasonnav.speech: pyttsx3 + vosk)"),
    "say_topic": ("/speech/say", "std_msgs/String: text to speak"),
    "heard_topic": ("/speech/heard", "std_msgs/String: recognised replies"),
    "listen_topic": ("/speech/listen", "std_msgs/Float32: open the microphone for this many seconds"),
    "speaking_topic": ("/speech/speaking", "std_msgs/Bool: the speaker is playing (optional)"),
    "words_per_second": (2.5, "speech duration estimate when speaking_topic is silent"),
    "button_topic": ("/buttons/press", "std_msgs/String: 'call' or 'floor:N'"),
    "button_result_topic": ("/buttons/result", "std_msgs/String JSON {target, pressed} (optional)"),
    "press_timeout": (1.0, "wall seconds to wait for a button result"),
    # outputs for RViz and monitoring
    "landmarks_topic": ("/reasonnav/landmarks", "visualization_msgs/MarkerArray of the memory bank"),
    "map_image_topic": ("/reasonnav/map_image", "sensor_msgs/Image: the decision map shown to the VLM"),
    "status_topic": ("/reasonnav/tree_status", "std_msgs/String: behaviour-tree status"),
    # the agent
    "input_timeout": (5.0, "wall seconds without /odom, /scan or the rgb stream after they first arrived before the "
                           "agent ends the episode 'robot not responding: <topics>'; 0: never"),
    "detector": ("", "object detector: sim, hog or owl; empty: the --detector flag of `reasonnav ros`"),
    "owl_model": ("", "with detector owl: local OWL-ViT/OWLv2 checkpoint folder; empty: the --owl-model flag"),
}

#: Inputs the agent cannot go on without: the input watchdog (:meth:`RosRobot.silent_inputs`) watches them.
WATCHED_INPUTS = ("odom_topic", "scan_topic", "rgb_topic")


class RosTopicTimeout(TimeoutError):
    """Topics the robot needs produced no message in time.

    Attributes:
        missing: the topic names without a message.
        timeout: seconds waited.
    """

    def __init__(self, missing: list[str], timeout: float, details: dict[str, str] | None = None) -> None:
        self.missing = list(missing)
        self.timeout = float(timeout)
        lines = [f"{t} ({details[t]})" if details and t in details else t for t in self.missing]
        super().__init__(
            f"no message within {timeout:.1f} s on: {', '.join(lines)}. Check that the drivers, slam_toolbox and "
            "Nav2 are running, the topic names (ROS parameters *_topic, or remapping), ROS_DOMAIN_ID and "
            "ROS_AUTOMATIC_DISCOVERY_RANGE; `ros2 topic list` shows what is published"
        )


class Speech(Protocol):
    """A local speech engine (``reasonnav.speech``) with the Robot protocol's four speech calls."""

    def say(self, text: str) -> None:
        """Start speaking."""

    def speaking(self) -> bool:
        """Whether still speaking."""

    def listen(self, timeout: float) -> None:
        """Start listening."""

    def heard(self) -> str | None:
        """Transcript once done, None while listening."""


@dataclass
class _Motion:
    """Book-keeping of the current base motion."""

    kind: str  # "nav" or "rotate"
    state: NavState
    start_time: float
    timeout: float
    goal: Pose2D | None = None
    tolerance: float = 0.3
    reason: str = ""
    # rotate
    angle: float = 0.0
    progress: float = 0.0
    last_yaw: float = 0.0
    # progress watch
    watch_pose: Pose2D | None = None
    watch_time: float = 0.0
    watch_progress: float = 0.0
    still_since: float | None = None
    # navigator status
    goal_id: bytes | None = None
    goal_sent: bool = False


def _qos(kind: str) -> Any:
    from rclpy.qos import (
        DurabilityPolicy,
        HistoryPolicy,
        QoSProfile,
        ReliabilityPolicy,
        qos_profile_sensor_data,
    )

    if kind == "sensor":
        return qos_profile_sensor_data
    if kind == "latched":
        return QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
    return QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


_CATEGORY_COLOURS = MARKER_COLORS


class RosRobot:
    """The Robot protocol on ROS 2 (slam_toolbox + Nav2 + drivers, or the simulator's bridge).

    Args:
        node_name: name of the node the robot creates.
        parameters: overrides of :data:`PARAMETERS` (also settable with ``--ros-args -p``).
        use_sim_time: follow /clock; None leaves it to the ``use_sim_time`` ROS parameter.
        speech: a local speech engine used when ``speech_mode`` is ``local``.
        ros_args: command-line ROS arguments passed to ``rclpy.init`` if rclpy is not initialised.
    """

    def __init__(
        self,
        node_name: str = "reasonnav_agent",
        parameters: dict[str, Any] | None = None,
        use_sim_time: bool | None = None,
        speech: Speech | None = None,
        ros_args: list[str] | None = None,
    ) -> None:
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.parameter import Parameter

        overrides = dict(parameters or {})
        unknown = sorted(set(overrides) - set(PARAMETERS) - {"use_sim_time"})
        if unknown:
            raise ValueError(f"unknown RosRobot parameter(s) {unknown}; known: {sorted(PARAMETERS)}")
        ensure_init(ros_args)
        import rclpy

        param_list = [Parameter(k, value=v) for k, v in overrides.items()]
        if use_sim_time is not None:
            param_list.append(Parameter("use_sim_time", value=bool(use_sim_time)))
        self.node = rclpy.create_node(node_name, parameter_overrides=param_list)
        for name, (default, description) in PARAMETERS.items():
            self._declare(name, default, description)
        self.p: dict[str, Any] = {name: self.node.get_parameter(name).value for name in PARAMETERS}
        self._validate_parameters()
        self._lock = threading.Lock()
        self._latest: dict[str, Any] = {}
        self._received: dict[str, float] = {}
        self._received_wall: dict[str, float] = {}  # time.monotonic() of the last message, per parameter key
        self._odom_hist: deque[tuple[float, Pose2D]] = deque(maxlen=600)
        self._map_pose: tuple[float, Pose2D] | None = None
        self._streams: dict[str, dict[str, deque[tuple[float, Any]]]] = {
            "low": {k: deque(maxlen=8) for k in ("rgb", "depth", "pose", "seg")},
            "full": {k: deque(maxlen=4) for k in ("rgb", "depth", "pose", "seg")},
        }
        self._frame_cache: dict[str, tuple[tuple, CameraFrame]] = {}
        self._grid: OccupancyGrid | None = None
        self._grid_msg: Any = None
        self._motion: _Motion | None = None
        self._pan_tilt_cmd: tuple[float, float] | None = None
        self._pan_tilt_cmd_time = 0.0
        self._say_time: float | None = None
        self._say_estimate = 0.0
        self._speaking_seen_since_say = False
        self._listen: tuple[float, float] | None = None
        self._heard: deque[tuple[float, str]] = deque(maxlen=20)
        self._button_results: deque[tuple[float, dict[str, Any]]] = deque(maxlen=20)
        self._nav_status: dict[bytes, tuple[float, int]] = {}
        self._last_pose_seen: Pose2D | None = None
        self._pose_updated = False
        self._speech = speech
        self._closed = False
        self._warned: set[str] = set()
        if self.p["speech_mode"] == "local" and self._speech is None:
            self._speech = _local_speech()
        self._make_io()
        self.executor = SingleThreadedExecutor(context=self.node.context)
        self.executor.add_node(self.node)

    # -- set-up ---------------------------------------------------------------------------
    def _declare(self, name: str, default: Any, description: str) -> None:
        from rcl_interfaces.msg import ParameterDescriptor

        self.node.declare_parameter(name, default, ParameterDescriptor(description=description))

    def _validate_parameters(self) -> None:
        p = self.p
        if p["image_qos"] not in ("reliable", "best_effort"):
            raise ValueError(f"parameter image_qos must be 'reliable' or 'best_effort', got {p['image_qos']!r}")
        if p["speech_mode"] not in ("topic", "local"):
            raise ValueError(f"parameter speech_mode must be 'topic' or 'local', got {p['speech_mode']!r}")
        if len(list(p["camera_mount_xyz"])) != 3:
            raise ValueError(f"parameter camera_mount_xyz must have 3 numbers, got {p['camera_mount_xyz']!r}")
        for name in ("capture_timeout", "stall_time", "nav_timeout", "rotate_max_speed", "rotate_tolerance"):
            if not float(p[name]) > 0:
                raise ValueError(f"parameter {name} must be > 0, got {p[name]!r}")
        if not float(p["input_timeout"]) >= 0:
            raise ValueError(f"parameter input_timeout must be >= 0 s, got {p['input_timeout']!r}")
        if p["detector"] not in ("", "sim", "hog", "owl"):
            raise ValueError(f"parameter detector must be 'sim', 'hog' or 'owl', got {p['detector']!r}")

    def _make_io(self) -> None:
        from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, Twist
        from nav_msgs.msg import OccupancyGrid as GridMsg
        from nav_msgs.msg import Odometry, Path
        from sensor_msgs.msg import CameraInfo, Image, JointState
        from sensor_msgs.msg import LaserScan as ScanMsg
        from std_msgs.msg import Bool, Float32, Int32, String
        from visualization_msgs.msg import MarkerArray

        p, n = self.p, self.node
        self._topics: dict[str, str] = {}

        def sub(key: str, msg_type: Any, qos: str, cb: Any = None) -> None:
            topic = str(p[key])
            if not topic:
                return
            self._topics[key] = topic
            n.create_subscription(msg_type, topic, cb or (lambda m, k=key: self._store(k, m)), _qos(qos))

        sub("map_topic", GridMsg, "latched", self._on_map)
        sub("odom_topic", Odometry, "sensor", self._on_odom)
        sub("map_pose_topic", PoseWithCovarianceStamped, "default", self._on_map_pose)
        sub("scan_topic", ScanMsg, "sensor")
        sub("floor_topic", Int32, "latched")
        sub("camera_info_topic", CameraInfo, "sensor" if p["image_qos"] == "best_effort" else "default")
        sub("full_camera_info_topic", CameraInfo, "default")
        for stream, keys in (("low", ("rgb_topic", "depth_topic", "camera_pose_topic", "segmentation_topic")),
                             ("full", ("full_image_topic", "full_depth_topic", "full_camera_pose_topic", ""))):
            for part, key in zip(("rgb", "depth", "pose", "seg"), keys, strict=True):
                if not key:
                    continue
                mtype = PoseStamped if part == "pose" else Image
                sub(key, mtype, "sensor" if p["image_qos"] == "best_effort" else "default",
                    lambda m, s=stream, q=part, k=key: self._on_stream(s, q, k, m))
        sub("plan_topic", Path, "default")
        sub("joint_states_topic", JointState, "sensor")
        sub("heard_topic", String, "default", self._on_heard)
        sub("speaking_topic", Bool, "default", self._on_speaking)
        sub("button_result_topic", String, "default", self._on_button_result)
        if p["nav_status_topic"]:
            from action_msgs.msg import GoalStatusArray

            sub("nav_status_topic", GoalStatusArray, "default", self._on_nav_status)

        def pub(key: str, msg_type: Any, qos: str = "default") -> Any:
            return n.create_publisher(msg_type, p[key], _qos(qos)) if p[key] else None

        self._goal_pub = pub("goal_topic", PoseStamped)
        self._cmd_pub = pub("cmd_vel_topic", Twist)
        self._head_pub = pub("pan_tilt_command_topic", JointState)
        self._say_pub = pub("say_topic", String)
        self._listen_pub = pub("listen_topic", Float32)
        self._button_pub = pub("button_topic", String)
        self._capture_pub = pub("capture_topic", String)
        self._landmarks_pub = pub("landmarks_topic", MarkerArray)
        self._map_image_pub = pub("map_image_topic", Image)
        self._status_pub = pub("status_topic", String)
        self._cancel_client = None
        if p["nav_cancel_service"]:
            from action_msgs.srv import CancelGoal

            self._cancel_client = n.create_client(CancelGoal, p["nav_cancel_service"])

    # -- callbacks (run inside spin_once, in this thread; the lock guards readers anyway) -----
    def _store(self, key: str, msg: Any) -> None:
        with self._lock:
            self._latest[key] = msg
            self._received[key] = self.clock()
            self._received_wall[key] = time.monotonic()

    def silent_inputs(self, timeout: float | None = None, keys: Iterable[str] = WATCHED_INPUTS) -> list[str]:
        """Topics among ``keys`` (default :data:`WATCHED_INPUTS`) silent for more than ``timeout`` wall seconds.

        Measured on the wall clock, so a dead simulator (whose /clock stopped too) is noticed. Only
        topics that delivered once count (before that, :meth:`wait_for_topics` is the check).

        Args:
            timeout: wall seconds; default the ``input_timeout`` parameter (0: never silent).
            keys: parameter names of the topics to watch.
        """
        limit = float(self.p["input_timeout"] if timeout is None else timeout)
        if limit <= 0:
            return []
        now = time.monotonic()
        with self._lock:
            return [self._topics[k] for k in keys
                    if k in self._topics and k in self._received_wall and now - self._received_wall[k] > limit]

    def _on_map(self, msg: Any) -> None:
        with self._lock:
            self._grid_msg = msg
            self._grid = None  # converted lazily: most ticks never look at the map
        self._store("map_topic", msg)

    def _on_odom(self, msg: Any) -> None:
        t = convert.stamp_to_sec(msg.header.stamp)
        with self._lock:
            self._odom_hist.append((t, convert.pose_to_pose2d(msg.pose.pose)))
            self._pose_updated = True
        self._store("odom_topic", msg)

    def _on_map_pose(self, msg: Any) -> None:
        with self._lock:
            self._map_pose = (convert.stamp_to_sec(msg.header.stamp), convert.pose_to_pose2d(msg.pose.pose))
            self._pose_updated = True
        self._store("map_pose_topic", msg)

    def _on_stream(self, stream: str, part: str, key: str, msg: Any) -> None:
        with self._lock:
            self._streams[stream][part].append((convert.stamp_to_sec(msg.header.stamp), msg))
        self._store(key, msg)

    def _on_heard(self, msg: Any) -> None:
        with self._lock:
            self._heard.append((self.clock(), str(msg.data)))
        self._store("heard_topic", msg)

    def _on_speaking(self, msg: Any) -> None:
        if msg.data and self._say_time is not None:
            self._speaking_seen_since_say = True
        self._store("speaking_topic", msg)

    def _on_button_result(self, msg: Any) -> None:
        try:
            data = json.loads(msg.data)
        except json.JSONDecodeError:
            self._warn_once("button_json", f"ignoring a non-JSON button result {msg.data!r}")
            return
        with self._lock:
            self._button_results.append((self.clock(), data))

    def _on_nav_status(self, msg: Any) -> None:
        with self._lock:
            for st in msg.status_list:
                gid = bytes(st.goal_info.goal_id.uuid)
                self._nav_status[gid] = (convert.stamp_to_sec(st.goal_info.stamp), int(st.status))
            if len(self._nav_status) > 200:
                for gid in list(self._nav_status)[:-100]:
                    del self._nav_status[gid]
        self._store("nav_status_topic", msg)

    def _warn_once(self, key: str, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.node.get_logger().warning(text)

    # -- time -----------------------------------------------------------------------------
    def clock(self) -> float:
        """The node's clock in seconds (ROS time: /clock when use_sim_time is true)."""
        return self.node.get_clock().now().nanoseconds * 1e-9

    def spin_once(self, dt: float) -> None:
        """Process callbacks and step the base controllers for ``dt`` seconds of the node's clock.

        Returns early after ``max(1, 20 dt)`` wall seconds if the clock does not advance (for
        example a simulator publishing /clock was paused), so a caller never hangs.
        """
        if self._closed:
            raise RuntimeError("RosRobot was shut down")
        start = self.clock()
        wall0 = time.monotonic()
        wall_cap = max(1.0, 20.0 * dt)
        while True:
            remaining = dt - (self.clock() - start)
            if remaining <= 0 or time.monotonic() - wall0 > wall_cap:
                break
            self.executor.spin_once(timeout_sec=min(max(remaining, 0.0), 0.02))
            self._control_step()
        self._control_step()

    def _spin_wall(self, seconds: float, until: Any = None) -> bool:
        """Spin for up to ``seconds`` wall time, stopping early once ``until()`` is true."""
        wall0 = time.monotonic()
        while time.monotonic() - wall0 < seconds:
            if until is not None and until():
                return True
            self.executor.spin_once(timeout_sec=0.02)
            self._control_step()
        return bool(until is not None and until())

    def wait_for_topics(self, timeout: float = 10.0, topics: Iterable[str] | None = None) -> None:
        """Spin until every required topic has delivered a message.

        Args:
            timeout: wall seconds.
            topics: parameter names (``"map_topic"``...) or topic names; default: map, odom (and
                the map pose when configured), scan, rgb, depth and camera info, plus /clock when
                ``use_sim_time`` is on.

        Raises:
            RosTopicTimeout: naming the topics that stayed silent (and whether anyone publishes them).
        """
        if topics is None:
            keys = ["map_topic", "odom_topic", "map_pose_topic", "scan_topic", "rgb_topic", "depth_topic",
                    "camera_info_topic"]
            keys = [k for k in keys if k in self._topics]
        else:
            by_topic = {v: k for k, v in self._topics.items()}
            keys = []
            for t in topics:
                if t in self._topics:
                    keys.append(t)
                elif t in by_topic:
                    keys.append(by_topic[t])
                else:
                    raise ValueError(f"{t!r} is not a topic this robot subscribes to: {sorted(self._topics.values())}")
        sim_time = bool(self.node.get_parameter("use_sim_time").value)

        def ready() -> bool:
            with self._lock:
                ok = all(k in self._latest for k in keys)
            return ok and (not sim_time or self.clock() > 0.0)

        if self._spin_wall(timeout, ready):
            return
        with self._lock:
            missing_keys = [k for k in keys if k not in self._latest]
        missing = [self._topics[k] for k in missing_keys]
        details = {}
        for t in missing:
            n_pub = self.node.count_publishers(t)
            details[t] = "no publisher" if n_pub == 0 else f"{n_pub} publisher(s) but no message: QoS or type mismatch?"
        if sim_time and self.clock() <= 0.0:
            missing.append("/clock")
            details["/clock"] = "use_sim_time is true but no clock arrived"
        raise RosTopicTimeout(missing, timeout, details)

    def has(self, key: str) -> bool:
        """Whether a message arrived on the topic of parameter ``key`` (e.g. ``"scan_topic"``)."""
        with self._lock:
            return key in self._latest

    # -- state ----------------------------------------------------------------------------
    def _odom_at(self, t: float | None) -> Pose2D | None:
        with self._lock:
            hist = list(self._odom_hist)
        if not hist:
            return None
        if t is None:
            return hist[-1][1]
        return min(hist, key=lambda e: abs(e[0] - t))[1]

    def _pose_at(self, t: float | None = None) -> Pose2D | None:
        odom_now = self._odom_at(t)
        if not self.p["map_pose_topic"]:
            return odom_now
        with self._lock:
            mp = self._map_pose
        if mp is None:
            return odom_now
        if odom_now is None:
            return mp[1]
        # map->odom correction from the last map-frame estimate and the odometry at its stamp.
        odom_then = self._odom_at(mp[0])
        assert odom_then is not None
        map_T_odom = convert.compose(mp[1], convert.inverse(odom_then))
        return convert.compose(map_T_odom, odom_now)

    def pose(self) -> Pose2D:
        """The latest map-frame pose estimate (origin with yaw 0 before any pose message)."""
        p = self._pose_at()
        if p is None:
            self._warn_once("no_pose", f"no pose yet on {self.p['odom_topic']}; reporting (0, 0, 0)")
            return Pose2D(0.0, 0.0, 0.0)
        return p

    def floor(self) -> int:
        """The latest /floor value, or the ``initial_floor`` parameter."""
        with self._lock:
            msg = self._latest.get("floor_topic")
        return int(msg.data) if msg is not None else int(self.p["initial_floor"])

    def occupancy(self) -> OccupancyGrid:
        """The latest SLAM map; a 4 m square of unknown around the robot before the first one."""
        with self._lock:
            grid, msg = self._grid, self._grid_msg
        if grid is None and msg is not None:
            grid = convert.occupancy_from_msg(msg)
            with self._lock:
                if self._grid_msg is msg:
                    self._grid = grid
        if grid is None:
            pose = self.pose()
            res = 0.05
            return OccupancyGrid(np.full((80, 80), -1, dtype=np.int8), res, (pose.x - 2.0, pose.y - 2.0), self.clock())
        return grid

    def scan(self) -> LaserScan | None:
        """The latest lidar scan (pose = the estimate at its stamp), or None before the first one."""
        with self._lock:
            msg = self._latest.get("scan_topic")
        if msg is None:
            return None
        t = convert.stamp_to_sec(msg.header.stamp)
        return convert.scan_from_msg(msg, self._pose_at(t) or Pose2D(0.0, 0.0, 0.0))

    # -- camera ---------------------------------------------------------------------------
    def _kinematic_camera(self, t: float) -> np.ndarray:
        base = self._pose_at(t) or Pose2D(0.0, 0.0, 0.0)
        pan, tilt = self.pan_tilt()
        if self.p["tilt_up_positive"]:
            tilt = -tilt  # a positive rotation about y pitches the view down (REP 103)
        mx, my, mz = (float(v) for v in self.p["camera_mount_xyz"])

        def rz(a: float) -> np.ndarray:
            return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

        ry = np.array([[math.cos(tilt), 0, math.sin(tilt)], [0, 1, 0], [-math.sin(tilt), 0, math.cos(tilt)]])
        # optical (x right, y down, z forward) -> body (x forward, y left, z up)
        r_opt = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
        t_mat = np.eye(4)
        t_mat[:3, :3] = rz(base.yaw) @ rz(pan) @ ry @ r_opt
        c, s = math.cos(base.yaw), math.sin(base.yaw)
        t_mat[:3, 3] = (base.x + c * mx - s * my, base.y + s * mx + c * my, mz)
        return t_mat

    def _assemble(self, stream: str) -> CameraFrame | None:
        slop = float(self.p["sync_slop"])
        with self._lock:
            parts = {k: list(v) for k, v in self._streams[stream].items()}
            if stream == "full":
                # the stream's camera pose at the same stamp is as good (same base pose and head angles)
                parts["pose"] = sorted(parts["pose"] + list(self._streams["low"]["pose"]), key=lambda e: e[0])
            info = self._latest.get("camera_info_topic" if stream == "low" else "full_camera_info_topic")
        if not parts["rgb"] or not parts["depth"] or info is None:
            return None

        def nearest(key: str, t: float) -> Any:
            cands = [(abs(s - t), m) for s, m in parts[key] if abs(s - t) <= slop]
            return min(cands, key=lambda e: e[0])[1] if cands else None

        # Parts of one frame travel on separate topics and may arrive in any order: take the newest
        # rgb with the most parts in (depth + pose + segmentation, then depth + pose). While a camera
        # pose stream is live, a frame without its pose is not ready (the kinematic model would be
        # a worse guess); without one, the pan-tilt kinematic model places the camera.
        newest = parts["rgb"][-1][0]
        live = [k for k in ("pose", "seg") if parts[k] and parts[k][-1][0] >= newest - 2.0]
        pose_key = "camera_pose_topic" if stream == "low" else "full_camera_pose_topic"
        if "pose" not in live and pose_key in self._topics and self.node.count_publishers(self._topics[pose_key]):
            live.insert(0, "pose")  # a pose publisher exists: its message is on the way
        tiers = [live, [k for k in live if k == "pose"]]
        chosen = None
        for want in tiers:
            for t, msg in reversed(parts["rgb"]):
                if nearest("depth", t) is not None and all(nearest(k, t) is not None for k in want):
                    chosen = (t, msg)
                    break
            if chosen is not None:
                break
        if chosen is None:
            return None
        t, rgb_msg = chosen
        depth_msg, pose_msg, seg_msg = nearest("depth", t), nearest("pose", t), nearest("seg", t)
        key = (t, id(rgb_msg), id(depth_msg), id(pose_msg), id(seg_msg), id(info))
        cached = self._frame_cache.get(stream)
        if cached is not None and cached[0] == key:
            return cached[1]
        rgb = convert.image_to_rgb(rgb_msg)
        depth = convert.image_to_depth(depth_msg)
        if depth.shape != rgb.shape[:2]:
            import cv2

            depth = cv2.resize(depth, (rgb.shape[1], rgb.shape[0]), interpolation=cv2.INTER_NEAREST)
        intr = convert.camera_info_intrinsics(info)
        if info.width and info.height and (info.width, info.height) != (rgb.shape[1], rgb.shape[0]):
            intr = convert.scale_intrinsics(intr, rgb.shape[1] / info.width, rgb.shape[0] / info.height)
        world_T_cam = convert.pose_to_matrix(pose_msg.pose) if pose_msg is not None else self._kinematic_camera(t)
        seg = convert.image_to_segmentation(seg_msg) if seg_msg is not None else None
        if seg is not None and seg.shape != rgb.shape[:2]:
            seg = None
        frame = CameraFrame(rgb=rgb, depth=depth, intrinsics=tuple(intr), world_T_cam=world_T_cam, stamp=t,
                            segmentation=seg, floor=self.floor())
        self._frame_cache[stream] = (key, frame)
        return frame

    def camera_frame(self, full_resolution: bool = False) -> CameraFrame | None:
        """The latest RGB-D frame; ``full_resolution`` requests one full-size frame and waits for it.

        The full-resolution request spins the node for at most ``capture_timeout`` wall seconds
        (callbacks and controllers keep running); on timeout the latest stream frame is returned
        and a warning logged once.
        """
        if not full_resolution or not self.p["full_image_topic"]:
            return self._assemble("low")
        if self._capture_pub is None:
            return self._assemble("full") or self._assemble("low")
        from std_msgs.msg import String

        t_req = self.clock()
        with self._lock:
            before = self._streams["full"]["rgb"][-1][0] if self._streams["full"]["rgb"] else -1.0
        self._capture_pub.publish(String(data=f"{t_req:.6f}"))

        got: list[CameraFrame] = []

        def fresh() -> bool:
            # every part of the requested frame must be in: rgb, depth (and its pose once a pose stream exists)
            with self._lock:
                parts = self._streams["full"]
                if not parts["rgb"] or parts["rgb"][-1][0] <= before or parts["rgb"][-1][0] < t_req - 1e-6:
                    return False
                t = parts["rgb"][-1][0]
                if not any(abs(s - t) < 1e-6 for s, _ in parts["depth"]):
                    return False
                poses = list(parts["pose"]) + list(self._streams["low"]["pose"])
                if "full_camera_pose_topic" in self._latest and not any(abs(s - t) < 1e-6 for s, _ in poses):
                    return False
            frame = self._assemble("full")
            if frame is None:
                return False
            got.append(frame)
            return True

        if self._spin_wall(float(self.p["capture_timeout"]), fresh) and got:
            return got[-1]
        with self._lock:
            have = {k: [round(t, 3) for t, _ in v] for k, v in self._streams["full"].items()}
        self._warn_once("capture", f"no full-resolution frame on {self.p['full_image_topic']} within "
                                   f"{self.p['capture_timeout']} s (requested at {t_req:.3f} s, have {have}); "
                                   "using the detection stream")
        return self._assemble("low")

    # -- camera head ----------------------------------------------------------------------
    def set_pan_tilt(self, pan: float, tilt: float) -> None:
        """Command the head to (pan, tilt) radians on the JointState command topic."""
        from sensor_msgs.msg import JointState

        if not (math.isfinite(pan) and math.isfinite(tilt)):
            raise ValueError(f"pan/tilt must be finite radians, got ({pan!r}, {tilt!r})")
        self._pan_tilt_cmd = (float(pan), float(tilt))
        self._pan_tilt_cmd_time = self.clock()
        if self._head_pub is not None:
            msg = JointState()
            msg.header.stamp = self.node.get_clock().now().to_msg()
            msg.name = [self.p["pan_joint"], self.p["tilt_joint"]]
            msg.position = [float(pan), float(tilt)]
            self._head_pub.publish(msg)

    def _joint_pan_tilt(self) -> tuple[float, float] | None:
        with self._lock:
            msg = self._latest.get("joint_states_topic")
        if msg is None:
            return None
        names = list(msg.name)
        try:
            return (float(msg.position[names.index(self.p["pan_joint"])]),
                    float(msg.position[names.index(self.p["tilt_joint"])]))
        except (ValueError, IndexError):
            self._warn_once("joints", f"joint states lack {self.p['pan_joint']!r}/{self.p['tilt_joint']!r}: {names}")
            return None

    def pan_tilt(self) -> tuple[float, float]:
        """(pan, tilt) radians from the joint states; the last command (or zero) without them."""
        js = self._joint_pan_tilt()
        if js is not None:
            return js
        return self._pan_tilt_cmd or (0.0, 0.0)

    def pan_tilt_reached(self, tolerance: float = 0.02) -> bool:
        """Whether the head is within ``tolerance`` radians of the last command."""
        if self._pan_tilt_cmd is None:
            return True
        js = self._joint_pan_tilt()
        if js is None:
            return self.clock() - self._pan_tilt_cmd_time >= float(self.p["pan_tilt_open_loop_time"])
        return all(abs(wrap_angle(a - b)) <= tolerance for a, b in zip(js, self._pan_tilt_cmd, strict=True))

    # -- base -----------------------------------------------------------------------------
    def _publish_twist(self, wz: float) -> None:
        from geometry_msgs.msg import Twist

        if self._cmd_pub is not None:
            msg = Twist()
            msg.angular.z = float(wz)
            self._cmd_pub.publish(msg)

    def _send_goal(self, m: _Motion) -> None:
        assert m.goal is not None and self._goal_pub is not None
        self._goal_pub.publish(convert.pose2d_to_pose_stamped(m.goal, self.p["map_frame"], max(self.clock(), 0.0)))
        m.goal_sent = self._goal_pub.get_subscription_count() > 0

    def navigate_to(self, goal: Pose2D, tolerance: float = 0.3) -> None:
        """Publish ``goal`` on the goal topic; completion is judged from the pose (and Nav2's status)."""
        if not all(math.isfinite(v) for v in goal.as_tuple()):
            raise ValueError(f"navigation goal must be finite, got {goal}")
        if tolerance <= 0:
            raise ValueError(f"navigation tolerance must be > 0 m, got {tolerance}")
        if self._goal_pub is None:
            raise RuntimeError("parameter goal_topic is empty: this robot cannot navigate")
        if self._motion is not None and self._motion.kind == "rotate" and self._motion.state == NavState.ACTIVE:
            self._publish_twist(0.0)
        now = self.clock()
        here = self.pose()
        timeout = float(self.p["nav_timeout"]) + float(self.p["nav_timeout_per_metre"]) * here.distance_to(goal)
        m = _Motion(kind="nav", state=NavState.ACTIVE, start_time=now, timeout=timeout, goal=goal,
                    tolerance=float(tolerance), watch_pose=here, watch_time=now)
        self._motion = m
        self._send_goal(m)

    def rotate(self, angle: float) -> None:
        """Start an in-place turn by ``angle`` radians, closed-loop on the pose via cmd_vel."""
        if not math.isfinite(angle):
            raise ValueError(f"rotation angle must be finite, got {angle!r}")
        if self._cmd_pub is None:
            raise RuntimeError("parameter cmd_vel_topic is empty: this robot cannot turn")
        if self._motion is not None and self._motion.kind == "nav" and self._motion.state == NavState.ACTIVE:
            self._cancel_navigator()
        now = self.clock()
        here = self.pose()
        timeout = float(self.p["rotate_timeout_factor"]) * abs(angle) / float(self.p["rotate_max_speed"]) + 5.0
        self._motion = _Motion(kind="rotate", state=NavState.ACTIVE, start_time=now, timeout=timeout,
                               goal=Pose2D(here.x, here.y, wrap_angle(here.yaw + angle)), angle=float(angle),
                               last_yaw=here.yaw, watch_pose=here, watch_time=now)
        self._pose_updated = True

    def navigation_status(self) -> NavStatus:
        """The current or last base motion (IDLE before the first)."""
        self._control_step()
        m = self._motion
        if m is None:
            return NavStatus(NavState.IDLE)
        path: list[tuple[float, float]] = []
        if m.kind == "nav" and m.state == NavState.ACTIVE:
            with self._lock:
                plan = self._latest.get("plan_topic")
            if plan is not None and convert.stamp_to_sec(plan.header.stamp) >= m.start_time - 1e-3:
                path = [(float(ps.pose.position.x), float(ps.pose.position.y)) for ps in plan.poses]
        return NavStatus(m.state, m.reason, m.goal, path)

    def _finish(self, state: NavState, reason: str = "") -> None:
        m = self._motion
        assert m is not None
        m.state, m.reason = state, reason
        if m.kind == "rotate":
            self._publish_twist(0.0)
        elif state != NavState.SUCCEEDED:
            self._cancel_navigator()

    def _cancel_navigator(self) -> None:
        """Stop Nav2: cancel all goals through its action service, else re-goal the current pose."""
        if self._cancel_client is not None and self._cancel_client.service_is_ready():
            from action_msgs.srv import CancelGoal

            self._cancel_client.call_async(CancelGoal.Request())  # zero id and stamp: cancel all goals
        elif self._goal_pub is not None:
            here = self.pose()
            self._goal_pub.publish(convert.pose2d_to_pose_stamped(here, self.p["map_frame"], max(self.clock(), 0.0)))
        self._publish_twist(0.0)

    def cancel(self) -> None:
        """Cancel the current base motion; the base stops (CANCELED)."""
        m = self._motion
        if m is None or m.state != NavState.ACTIVE:
            self._publish_twist(0.0)
            return
        self._finish(NavState.CANCELED, "canceled")
        if m.kind == "nav":
            self._cancel_navigator()

    def _control_step(self) -> None:
        m = self._motion
        if m is None or m.state != NavState.ACTIVE:
            return
        if not self._pose_updated and m.kind == "rotate":
            return
        self._pose_updated = False
        now = self.clock()
        pose = self._pose_at()
        if pose is None:
            return
        if now - m.start_time > m.timeout:
            self._finish(NavState.FAILED, "timeout")
            return
        if m.kind == "rotate":
            self._rotate_step(m, pose, now)
        else:
            self._nav_step(m, pose, now)

    def _progress(self, m: _Motion, pose: Pose2D, now: float, amount: float) -> bool:
        """Track progress; True if the motion stalled for stall_time."""
        assert m.watch_pose is not None
        moved = pose.distance_to(m.watch_pose) >= float(self.p["stall_distance"])
        turned = abs(wrap_angle(pose.yaw - m.watch_pose.yaw)) >= float(self.p["stall_angle"])
        advanced = abs(amount - m.watch_progress) >= float(self.p["stall_angle"])
        if moved or turned or advanced:
            m.watch_pose, m.watch_time, m.watch_progress = pose, now, amount
            m.still_since = None
            return False
        if m.still_since is None:
            m.still_since = now
        return now - m.watch_time > float(self.p["stall_time"])

    def _rotate_step(self, m: _Motion, pose: Pose2D, now: float) -> None:
        m.progress += wrap_angle(pose.yaw - m.last_yaw)
        m.last_yaw = pose.yaw
        remaining = m.angle - m.progress
        if abs(remaining) <= float(self.p["rotate_tolerance"]):
            self._finish(NavState.SUCCEEDED)
            return
        if self._progress(m, pose, now, m.progress):
            self._finish(NavState.FAILED, "stuck")
            return
        speed = min(float(self.p["rotate_max_speed"]),
                    max(float(self.p["rotate_min_speed"]), float(self.p["rotate_gain"]) * abs(remaining)))
        self._publish_twist(math.copysign(speed, remaining))

    def _nav_step(self, m: _Motion, pose: Pose2D, now: float) -> None:
        assert m.goal is not None
        if not m.goal_sent and self._goal_pub is not None and self._goal_pub.get_subscription_count() > 0:
            self._send_goal(m)  # the navigator was not discovered yet when the goal was first published
        dist = pose.distance_to(m.goal)
        yaw_err = abs(wrap_angle(pose.yaw - m.goal.yaw))
        nav = self._navigator_state(m)
        if nav == 6:  # ABORTED
            self._finish(NavState.FAILED, "navigator aborted the goal (no path or blocked)")
            return
        if nav == 5:  # CANCELED, not by us (we set CANCELED ourselves before cancelling)
            self._finish(NavState.FAILED, "navigator canceled the goal (preempted)")
            return
        if dist <= m.tolerance and (yaw_err <= float(self.p["yaw_tolerance"]) or nav == 4):
            self._finish(NavState.SUCCEEDED)
            return
        if nav == 4:
            self._finish(NavState.FAILED, f"navigator reached its goal but the robot is {dist:.2f} m from it")
            return
        stalled = self._progress(m, pose, now, 0.0)
        if dist <= m.tolerance and m.still_since is not None and now - m.still_since >= float(self.p["settle_time"]):
            self._finish(NavState.SUCCEEDED)
            return
        if stalled:
            self._finish(NavState.FAILED, "stuck")

    def _navigator_state(self, m: _Motion) -> int | None:
        """Nav2's status code of our goal: the first goal accepted after we sent it."""
        with self._lock:
            if m.goal_id is None:
                fresh = [(t, gid) for gid, (t, _s) in self._nav_status.items() if t >= m.start_time - 0.5]
                if not fresh:
                    return None
                m.goal_id = min(fresh)[1]
            entry = self._nav_status.get(m.goal_id)
        return entry[1] if entry else None

    # -- people and buttons ---------------------------------------------------------------
    def say(self, text: str) -> None:
        """Start saying ``text`` (published on the say topic, or the local engine)."""
        if self._speech is not None:
            self._speech.say(text)
            return
        from std_msgs.msg import String

        if self._say_pub is None:
            raise RuntimeError("parameter say_topic is empty and no local speech engine: the robot cannot speak")
        self._say_time = self.clock()
        self._say_estimate = len(text.split()) / float(self.p["words_per_second"]) + 0.5
        self._speaking_seen_since_say = False
        self._say_pub.publish(String(data=str(text)))

    def speaking(self) -> bool:
        """Whether the last :meth:`say` is still playing (speaking topic, else a duration estimate)."""
        if self._speech is not None:
            return self._speech.speaking()
        if self._say_time is None:
            return False
        elapsed = self.clock() - self._say_time
        with self._lock:
            msg = self._latest.get("speaking_topic")
        if msg is not None:
            if msg.data:
                return elapsed < 10.0 * self._say_estimate + 10.0  # never forever on a stuck flag
            return not self._speaking_seen_since_say and elapsed < self._say_estimate
        return elapsed < self._say_estimate

    def listen(self, timeout: float) -> None:
        """Open the microphone for ``timeout`` seconds of robot time."""
        if self._speech is not None:
            self._speech.listen(timeout)
            return
        from std_msgs.msg import Float32

        if not timeout > 0:
            raise ValueError(f"listen timeout must be > 0 s, got {timeout!r}")
        self._listen = (self.clock(), float(timeout))
        if self._listen_pub is not None:
            self._listen_pub.publish(Float32(data=float(timeout)))

    def heard(self) -> str | None:
        """The first reply heard since :meth:`listen`; "" after the timeout; None while listening."""
        if self._speech is not None:
            return self._speech.heard()
        if self._listen is None:
            return ""
        t0, timeout = self._listen
        with self._lock:
            replies = [text for t, text in self._heard if t >= t0 and text.strip()]
        if replies:
            return replies[0]
        # half a second of grace for the transcript to travel after the microphone closes
        return "" if self.clock() - t0 >= timeout + 0.5 else None

    def press(self, target: str) -> bool:
        """Publish a button press; True unless the button driver reports it was not pressed."""
        from std_msgs.msg import String

        if self._button_pub is None:
            return False
        t0 = self.clock()
        with self._lock:
            n_before = len(self._button_results)
        self._button_pub.publish(String(data=str(target)))
        if not self.p["button_result_topic"] or self.node.count_publishers(self.p["button_result_topic"]) == 0:
            self._warn_once("press", "no button result publisher: assuming presses succeed")
            return True

        def answered() -> bool:
            with self._lock:
                return any(r.get("target") == target for t, r in list(self._button_results)[n_before:] if t >= t0)

        if not self._spin_wall(float(self.p["press_timeout"]), answered):
            return False
        with self._lock:
            for _t, r in reversed(self._button_results):
                if r.get("target") == target:
                    return bool(r.get("pressed"))
        return False

    # -- publishing helpers (RViz, monitoring) -------------------------------------------
    def publish_landmarks(self, bank: Any) -> None:
        """Publish a memory bank (or an iterable of Landmarks) as a MarkerArray: a sphere and a label each."""
        from visualization_msgs.msg import Marker, MarkerArray

        if self._landmarks_pub is None:
            return
        landmarks = bank.objects() if hasattr(bank, "objects") else list(bank)
        stamp = self.node.get_clock().now().to_msg()
        arr = MarkerArray()
        clear = Marker()
        clear.action = Marker.DELETEALL
        arr.markers.append(clear)
        for i, lm in enumerate(landmarks):
            r, g, b = _CATEGORY_COLOURS.get(lm.category, (0.8, 0.8, 0.8))
            for j, kind in enumerate((Marker.SPHERE, Marker.TEXT_VIEW_FACING)):
                mk = Marker()
                mk.header.frame_id = self.p["map_frame"]
                mk.header.stamp = stamp
                mk.ns = lm.category
                mk.id = 2 * i + j
                mk.type = kind
                mk.action = Marker.ADD
                mk.pose.position.x, mk.pose.position.y = float(lm.position[0]), float(lm.position[1])
                mk.pose.position.z = float(lm.position[2]) + (0.35 if j else 0.0)
                mk.pose.orientation.w = 1.0
                mk.scale.x = mk.scale.y = mk.scale.z = 0.3 if j == 0 else 0.25
                mk.color.r, mk.color.g, mk.color.b = r, g, b
                mk.color.a = 0.5 if lm.visited and j == 0 else 1.0
                if j:
                    label = lm.info.get("label") if isinstance(lm.info, dict) else None
                    mk.text = f"{lm.id}" + (f" [{label}]" if label not in (None, "", -1, -2) else "")
                arr.markers.append(mk)
        self._landmarks_pub.publish(arr)

    def publish_map_image(self, img: np.ndarray) -> None:
        """Publish the decision map image (HxWx3 uint8 RGB) as sensor_msgs/Image rgb8."""
        if self._map_image_pub is not None:
            msg = convert.rgb_to_image(np.asarray(img), self.p["map_frame"], max(self.clock(), 0.0))
            self._map_image_pub.publish(msg)

    def publish_status(self, text: str) -> None:
        """Publish the behaviour tree's status (e.g. py_trees' unicode tree) as std_msgs/String."""
        from std_msgs.msg import String

        if self._status_pub is not None:
            self._status_pub.publish(String(data=str(text)))

    # -- lifecycle ------------------------------------------------------------------------
    def shutdown(self) -> None:
        """Cancel any motion, stop the base and destroy the node (idempotent)."""
        if self._closed:
            return
        try:
            if self._motion is not None and self._motion.state == NavState.ACTIVE:
                self.cancel()
            self._publish_twist(0.0)
            # let the cancel and the zero twist leave before the node goes
            self._spin_wall(0.1)
        finally:
            self._closed = True
            self.executor.remove_node(self.node)
            self.executor.shutdown(timeout_sec=0.5)
            self.node.destroy_node()

    def __enter__(self) -> RosRobot:
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown()


def _local_speech() -> Speech:
    """The local pyttsx3 + vosk engine from ``reasonnav.speech`` (written separately)."""
    try:
        import reasonnav.speech as speech_mod  # type: ignore[import-not-found]
    except ImportError as exc:
        raise RuntimeError(
            "speech_mode 'local' needs reasonnav.speech (pyttsx3 + vosk), which is not importable; "
            "use speech_mode 'topic'"
        ) from exc
    for factory in ("create_local_speech", "LocalSpeech", "create_speech"):
        if hasattr(speech_mod, factory):
            return getattr(speech_mod, factory)()
    raise RuntimeError("reasonnav.speech has no LocalSpeech/create_local_speech; use speech_mode 'topic'")
