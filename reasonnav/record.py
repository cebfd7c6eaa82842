"""Record an episode as a ROS 2 bag (MCAP storage) with standard common_interfaces messages.

A :class:`Recorder` is stepped once per tree tick by the episode loop (or the ROS agent node). It
reads what the agent sees (camera frames, lidar scans, the robot's own map, its pose, the memory
bank, the tree's state, the episode log's decisions and dialogue) and turns it into ROS 2 messages,
serialised once to CDR and handed to every sink: a :class:`BagSink` (a rosbag2 folder written with
the rosbags library: ``metadata.yaml`` + ``<name>.mcap``, zstd chunks) and/or the live Foxglove
server (:class:`reasonnav.live.LiveView`). ``ros2 bag info/play``, Foxglove and rosbags/mcap
readers open the bag without reasonnav installed.

Topics (message types from common_interfaces; rates are robot-clock maxima):

====================================  ==================================  ==========================
topic                                 type                                when
====================================  ==================================  ==========================
``/camera/image_raw/compressed``      sensor_msgs/msg/CompressedImage     each new stream frame (JPEG)
``/camera/camera_info``               sensor_msgs/msg/CameraInfo          with each image
``/scan``                             sensor_msgs/msg/LaserScan           each new scan
``/map``                              nav_msgs/msg/OccupancyGrid          1 Hz, when the map changed
``/odom``                             nav_msgs/msg/Odometry               10 Hz (the robot's estimate)
``/tf``                               tf2_msgs/msg/TFMessage              10 Hz: odom -> base_link, base_link -> camera
``/tf_static``                        tf2_msgs/msg/TFMessage              once (map -> odom)
``/ground_truth/pose``                geometry_msgs/msg/PoseStamped       10 Hz (simulator truth only)
``/plan``                             nav_msgs/msg/Path                   1 Hz, the path being followed
``/landmarks``                        visualization_msgs/msg/MarkerArray  on change (<= 1 Hz), every 5 s
``/decision_map``                     sensor_msgs/msg/CompressedImage     each decision (the PNG)
``/decisions``                        std_msgs/msg/String                 each decision (JSON)
``/speech``                           std_msgs/msg/String                 each utterance
``/tree``                             std_msgs/msg/String                 each tick a status changed, every 5 s
``/episode/log``                      std_msgs/msg/String                 each JSONL record
====================================  ==================================  ==========================

Frames: ``map`` (REP 103, x East), ``odom`` (= map: the robot's pose is its map estimate),
``base_link``, ``camera_optical`` (OpenCV optical convention). Stamps are the robot clock in
nanoseconds (simulated time starts at 0).
"""

from __future__ import annotations

import json
import math
import shutil
import struct
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from reasonnav.errors import UserError
from reasonnav.perception.landmarks import MARKER_COLORS
from reasonnav.types import matrix_to_quaternion

#: The topics a recording has and their ROS 2 message types.
TOPICS: dict[str, str] = {
    "/camera/image_raw/compressed": "sensor_msgs/msg/CompressedImage",
    "/camera/camera_info": "sensor_msgs/msg/CameraInfo",
    "/scan": "sensor_msgs/msg/LaserScan",
    "/map": "nav_msgs/msg/OccupancyGrid",
    "/odom": "nav_msgs/msg/Odometry",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/ground_truth/pose": "geometry_msgs/msg/PoseStamped",
    "/plan": "nav_msgs/msg/Path",
    "/landmarks": "visualization_msgs/msg/MarkerArray",
    "/decision_map": "sensor_msgs/msg/CompressedImage",
    "/decisions": "std_msgs/msg/String",
    "/speech": "std_msgs/msg/String",
    "/tree": "std_msgs/msg/String",
    "/episode/log": "std_msgs/msg/String",
}

#: ``--record`` choices: nothing, a bag always, or a bag kept only when the episode failed.
RECORD_MODES = ("none", "bag", "failures")

#: RGB per landmark category on /landmarks (visited ones are drawn grey): the ROS agent's colours.
CATEGORY_COLORS = MARKER_COLORS


class RecordError(UserError, ValueError):
    """A recording that cannot be made (bad mode, an existing bag folder)."""


@dataclass
class RecordConfig:
    """Rates (robot-clock Hz, maxima) and encoding of a recording.

    Attributes:
        camera_hz: JPEG frames per second (the stream's own rate is the ceiling: 5 Hz in the sim).
        scan_hz: lidar scans per second (10 Hz in the sim).
        odom_hz: /odom, /tf and /ground_truth/pose per second.
        map_hz: /map per second (slam_toolbox's shipped configs publish it every 5 s,
            ``map_update_interval: 5.0``); the last map is written when the recorder closes. At
            1 Hz the hospital map was 85 % of a bag's bytes and most of its compression CPU.
        landmarks_hz: /landmarks and /plan per second.
        tree_hz: /tree snapshots per second at most (ticks where a node's status changed, and every 5 s).
        jpeg_quality: OpenCV JPEG quality, 0-100.
    """

    camera_hz: float = 5.0
    scan_hz: float = 10.0
    odom_hz: float = 10.0
    map_hz: float = 0.2
    landmarks_hz: float = 1.0
    tree_hz: float = 10.0
    jpeg_quality: int = 80


class Sink(Protocol):
    """Where serialised messages go (a bag file, a live server)."""

    def add_topic(self, topic: str, msgtype: str, msgdef: str) -> None:
        """Declare a topic before its first message."""
        ...

    def write(self, topic: str, stamp_ns: int, data: bytes) -> None:
        """Write one CDR-serialised message."""
        ...

    def close(self) -> None:
        """Flush and release."""
        ...


@lru_cache(maxsize=1)
def typestore() -> Any:
    """The rosbags type store with ROS 2 Jazzy's message definitions (common_interfaces)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


@lru_cache(maxsize=64)
def msgdef(msgtype: str) -> str:
    """The full ``ros2msg`` definition text of ``msgtype`` (dependencies appended, as rosbag2 stores it)."""
    return str(typestore().generate_msgdef(msgtype, ros_version=2)[0])


class BagSink:
    """A rosbag2 folder with MCAP storage (``metadata.yaml`` + ``<folder>.mcap``), written by rosbags.

    Args:
        path: the bag folder; must not exist yet.
        compress: zstd-compress the MCAP chunks (readers decompress transparently).

    Raises:
        RecordError: the folder exists already.
    """

    def __init__(self, path: str | Path, compress: bool = True) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer

        self.path = Path(path)
        if self.path.exists():
            raise RecordError(f"bag folder {self.path} exists already; remove it or choose another --out")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        if compress:
            from rosbags.rosbag2 import CompressionFormat, CompressionMode

            self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        self._writer.open()
        self._connections: dict[str, Any] = {}
        self.counts: dict[str, int] = {}

    @property
    def mcap_path(self) -> Path:
        """The ``.mcap`` file inside the bag folder (what Foxglove opens)."""
        return self.path / f"{self.path.name}.mcap"

    def add_topic(self, topic: str, msgtype: str, msgdef: str) -> None:
        """Add a connection for ``topic``."""
        self._connections[topic] = self._writer.add_connection(topic, msgtype, typestore=typestore())
        self.counts[topic] = 0

    def write(self, topic: str, stamp_ns: int, data: bytes) -> None:
        """Write one message."""
        self._writer.write(self._connections[topic], stamp_ns, data)
        self.counts[topic] += 1

    def close(self) -> None:
        """Write the summary and ``metadata.yaml``."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None  # type: ignore[assignment]


# -- message builders ------------------------------------------------------------------------
def _t(stamp: float) -> Any:
    T = typestore().types
    sec = math.floor(stamp)
    return T["builtin_interfaces/msg/Time"](sec=int(sec), nanosec=int(round((stamp - sec) * 1e9)) % 1_000_000_000)


def _header(stamp: float, frame: str) -> Any:
    return typestore().types["std_msgs/msg/Header"](stamp=_t(stamp), frame_id=frame)


def _quat_yaw(yaw: float) -> Any:
    return typestore().types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def _quat_matrix(R: np.ndarray) -> Any:
    """Quaternion message of a 3x3 rotation matrix."""
    x, y, z, w = matrix_to_quaternion(R)
    return typestore().types["geometry_msgs/msg/Quaternion"](x=float(x), y=float(y), z=float(z), w=float(w))


def _point(x: float, y: float, z: float = 0.0) -> Any:
    return typestore().types["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=float(z))


def _pose(x: float, y: float, yaw: float, z: float = 0.0) -> Any:
    return typestore().types["geometry_msgs/msg/Pose"](position=_point(x, y, z), orientation=_quat_yaw(yaw))


def _transform(stamp: float, parent: str, child: str, xyz: Iterable[float], rot: Any) -> Any:
    T = typestore().types
    x, y, z = (float(v) for v in xyz)
    return T["geometry_msgs/msg/TransformStamped"](
        header=_header(stamp, parent), child_frame_id=child,
        transform=T["geometry_msgs/msg/Transform"](translation=T["geometry_msgs/msg/Vector3"](x=x, y=y, z=z),
                                                   rotation=rot))


def string_msg(text: str) -> Any:
    """std_msgs/String."""
    return typestore().types["std_msgs/msg/String"](data=text)


def compressed_image_msg(stamp: float, frame: str, fmt: str, data: bytes) -> Any:
    """sensor_msgs/CompressedImage (``fmt``: ``jpeg`` or ``png``)."""
    return typestore().types["sensor_msgs/msg/CompressedImage"](
        header=_header(stamp, frame), format=fmt, data=np.frombuffer(data, dtype=np.uint8))


def camera_info_msg(frame: Any, frame_id: str = "camera_optical") -> Any:
    """sensor_msgs/CameraInfo of a :class:`~reasonnav.types.CameraFrame` (pinhole, no distortion)."""
    fx, fy, cx, cy = (float(v) for v in frame.intrinsics)
    T = typestore().types
    return T["sensor_msgs/msg/CameraInfo"](
        header=_header(frame.stamp, frame_id), height=frame.height, width=frame.width, distortion_model="plumb_bob",
        d=np.zeros(5, dtype=np.float64), k=np.array([fx, 0, cx, 0, fy, cy, 0, 0, 1], dtype=np.float64),
        r=np.eye(3, dtype=np.float64).ravel(), p=np.array([fx, 0, cx, 0, 0, fy, cy, 0, 0, 0, 1, 0], dtype=np.float64),
        binning_x=0, binning_y=0,
        roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False))


def scan_msg(scan: Any, frame_id: str = "base_link") -> Any:
    """sensor_msgs/LaserScan of a :class:`~reasonnav.types.LaserScan` (inf where no return, REP 117)."""
    ranges = np.asarray(scan.ranges, dtype=np.float32)
    n = int(ranges.shape[0])
    return typestore().types["sensor_msgs/msg/LaserScan"](
        header=_header(scan.stamp, frame_id), angle_min=float(scan.angle_min),
        angle_max=float(scan.angle_min + scan.angle_increment * max(n - 1, 0)),
        angle_increment=float(scan.angle_increment), time_increment=0.0, scan_time=0.0, range_min=0.05,
        range_max=float(scan.range_max), ranges=ranges, intensities=np.zeros(0, dtype=np.float32))


def occupancy_msg(grid: Any, stamp: float, crop: bool = True) -> Any:
    """nav_msgs/OccupancyGrid (same layout as ours: row 0 is the southern edge, -1 unknown).

    With ``crop`` the message covers only the rows and columns that hold a known cell (its origin
    moves accordingly, as a growing SLAM map's does): the unknown margin is most of the grid.
    """
    T = typestore().types
    data = np.asarray(grid.data, dtype=np.int8)
    x0, y0 = float(grid.origin[0]), float(grid.origin[1])
    if crop:
        known = data >= 0
        rows, cols = np.flatnonzero(known.any(axis=1)), np.flatnonzero(known.any(axis=0))
        if rows.size and cols.size:
            r0, r1, c0, c1 = int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1
            data = data[r0:r1, c0:c1]
            x0, y0 = x0 + c0 * grid.resolution, y0 + r0 * grid.resolution
    h, w = data.shape
    info = T["nav_msgs/msg/MapMetaData"](map_load_time=_t(stamp), resolution=float(grid.resolution), width=w,
                                          height=h, origin=_pose(x0, y0, 0.0))
    return T["nav_msgs/msg/OccupancyGrid"](header=_header(stamp, "map"), info=info,
                                           data=np.ascontiguousarray(data).ravel())


def odometry_msg(pose: Any, stamp: float) -> Any:
    """nav_msgs/Odometry (``odom`` -> ``base_link``; twist left zero)."""
    T = typestore().types
    zeros = np.zeros(36, dtype=np.float64)
    twist = T["geometry_msgs/msg/Twist"](linear=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
                                         angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0))
    return T["nav_msgs/msg/Odometry"](
        header=_header(stamp, "odom"), child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=_pose(pose.x, pose.y, pose.yaw), covariance=zeros),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=zeros))


def pose_stamped_msg(pose: Any, stamp: float, frame: str = "map") -> Any:
    """geometry_msgs/PoseStamped."""
    return typestore().types["geometry_msgs/msg/PoseStamped"](header=_header(stamp, frame),
                                                              pose=_pose(pose.x, pose.y, pose.yaw))


def path_msg(points: list[tuple[float, float]], stamp: float) -> Any:
    """nav_msgs/Path in the map frame."""
    T = typestore().types
    poses = [T["geometry_msgs/msg/PoseStamped"](header=_header(stamp, "map"), pose=_pose(x, y, 0.0))
             for x, y in points]
    return T["nav_msgs/msg/Path"](header=_header(stamp, "map"), poses=poses)


def tf_msg(transforms: list[Any]) -> Any:
    """tf2_msgs/TFMessage."""
    return typestore().types["tf2_msgs/msg/TFMessage"](transforms=transforms)


def landmark_text(lm: Any) -> str:
    """What a landmark's label says on /landmarks: its id and the information attached to it."""
    info = getattr(lm, "info", {}) or {}
    parts = [lm.id]
    if info.get("label") not in (None, "", -1, "-1"):
        parts.append(f"label {info['label']}")
    if info.get("note"):
        parts.append(f"note: {str(info['note'])[:60]}")
    if info.get("rows"):
        parts.append(f"{len(info['rows'])} sign rows")
    if lm.visited:
        parts.append("(visited)")
    return " ".join(parts)


def markers_msg(landmarks: list[Any], stamp: float) -> Any:
    """visualization_msgs/MarkerArray: DELETEALL, one SPHERE_LIST per category, a text label per object.

    Visited landmarks are drawn in a grey, half transparent list of their own; an object's text
    names its id, the read label, note or sign rows, and "(visited)". Frontiers (many, and their ids
    are coordinates) get spheres only.
    """
    T = typestore().types
    Marker = T["visualization_msgs/msg/Marker"]
    dur = T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0)
    empty_img = compressed_image_msg(stamp, "", "", b"")

    def marker(ns: str, mid: int, mtype: int, action: int, pose: Any, scale: tuple[float, float, float],
               rgba: tuple[float, float, float, float], text: str = "") -> Any:
        return Marker(
            header=_header(stamp, "map"), ns=ns, id=mid, type=mtype, action=action, pose=pose,
            scale=T["geometry_msgs/msg/Vector3"](x=scale[0], y=scale[1], z=scale[2]),
            color=T["std_msgs/msg/ColorRGBA"](r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3]), lifetime=dur,
            frame_locked=False, points=[], colors=[], texture_resource="", texture=empty_img, uv_coordinates=[],
            text=text, mesh_resource="", mesh_file=T["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(
                0, dtype=np.uint8)), mesh_use_embedded_materials=False)

    out = [marker("", 0, Marker.CUBE, Marker.DELETEALL, _pose(0, 0, 0), (1.0, 1.0, 1.0), (0, 0, 0, 0))]
    groups: dict[tuple[str, bool], list[Any]] = {}
    for lm in landmarks:
        groups.setdefault((lm.category, bool(lm.visited)), []).append(lm)

    def height(lm: Any) -> float:
        return max(float(lm.position[2]) if len(lm.position) > 2 else 0.0, 0.3)

    mid = 1
    for (category, visited), items in groups.items():
        r, g, b = CATEGORY_COLORS.get(category, (1.0, 0.3, 0.6))
        rgba = (0.5, 0.5, 0.5, 0.5) if visited else (r, g, b, 0.9)
        spheres = marker(f"{category}{'_visited' if visited else ''}", mid, Marker.SPHERE_LIST, Marker.ADD,
                         _pose(0, 0, 0), (0.5, 0.5, 0.5), rgba)
        spheres.points = [_point(lm.position[0], lm.position[1], height(lm)) for lm in items]
        out.append(spheres)
        mid += 1
    for lm in landmarks:
        if lm.category == "frontier":
            continue
        out.append(marker(f"{lm.category}_text", mid, Marker.TEXT_VIEW_FACING, Marker.ADD,
                          _pose(lm.position[0], lm.position[1], 0.0, height(lm) + 0.6), (0.4, 0.4, 0.4),
                          (1.0, 1.0, 1.0, 1.0), landmark_text(lm)))
        mid += 1
    return T["visualization_msgs/msg/MarkerArray"](markers=out)


def serialize(msg: Any, msgtype: str) -> bytes:
    """CDR bytes of a rosbags message (what rosbag2 and Foxglove's ros2msg decoder read)."""
    return bytes(typestore().serialize_cdr(msg, msgtype))


# -- the recorder ----------------------------------------------------------------------------
@dataclass
class RecorderStats:
    """What a recorder wrote and what it cost.

    Attributes:
        counts: messages per topic.
        cpu_s: CPU seconds spent inside :meth:`Recorder.step` and :meth:`Recorder.close` (this thread).
        errors: messages that could not be built (their topic and error, at most 20 kept).
        cpu_by_topic: CPU seconds per topic group (the topic that starts it: /camera/... covers its
            camera_info and /tf entry, /odom its ground truth and /tf entry, /landmarks also /plan).
    """

    counts: dict[str, int] = field(default_factory=dict)
    cpu_s: float = 0.0
    cpu_by_topic: dict[str, float] = field(default_factory=dict)
    errors: list[str] = field(default_factory=list)


class Recorder:
    """Turn what the agent sees into ROS 2 messages for a bag and/or a live view.

    Args:
        sinks: where messages go (:class:`BagSink`, :class:`reasonnav.live.LiveView`).
        robot: the Robot (camera frames, scan, map, pose, navigation status).
        bank: the landmark memory bank (None: no /landmarks).
        log: the episode log (decisions, dialogue, every record on /episode/log); None: none.
        root: the behaviour tree's root (None: no /tree).
        truth: returns the simulator's true pose (None on a real robot: no /ground_truth/pose).
        config: rates and encoding.
    """

    def __init__(self, sinks: list[Any], robot: Any, *, bank: Any = None, log: Any = None, root: Any = None,
                 truth: Callable[[], Any] | None = None, config: RecordConfig | None = None) -> None:
        self.sinks = list(sinks)
        self.robot = robot
        self.bank = bank
        self.log = log
        self.root = root
        self.truth = truth
        self.config = config or RecordConfig()
        self.stats = RecorderStats(counts={t: 0 for t in TOPICS})
        self._next: dict[str, float] = {}
        self._last_frame = -math.inf
        self._last_scan = -math.inf
        self._last_map: tuple[float, int] | None = None
        self._last_tree: tuple[Any, ...] | None = None
        self._tree_keepalive = -math.inf
        self._tree_nodes: list[Any] | None = None
        self._last_landmarks: tuple[Any, ...] | None = None
        self._landmarks_keepalive = -math.inf
        self._log_index = 0
        self._closed = False
        for topic, msgtype in TOPICS.items():
            if topic == "/ground_truth/pose" and truth is None:
                continue
            for s in self.sinks:
                s.add_topic(topic, msgtype, msgdef(msgtype))
        self._static_sent = False
        self._tf: list[Any] = []
        self._info_cache: tuple[Any, bytearray] | None = None

    # -- plumbing ---------------------------------------------------------------------------
    def _emit(self, topic: str, msg: Any, stamp: float) -> None:
        self._emit_raw(topic, serialize(msg, TOPICS[topic]), stamp)

    def _emit_raw(self, topic: str, data: bytes, stamp: float) -> None:
        ns = max(0, int(round(stamp * 1e9)))
        for s in self.sinks:
            s.write(topic, ns, data)
        self.stats.counts[topic] += 1

    def _due(self, key: str, now: float, hz: float) -> bool:
        if hz <= 0:
            return False
        if now + 1e-9 >= self._next.get(key, -math.inf):
            self._next[key] = now + 1.0 / hz
            return True
        return False

    def _guarded(self, topic: str, fn: Callable[[], None]) -> None:
        c0 = time.thread_time()
        try:
            fn()
        except Exception as exc:  # a recording problem never ends an episode; it is counted and shown
            if len(self.stats.errors) < 20:
                self.stats.errors.append(f"{topic}: {type(exc).__name__}: {exc}")
        finally:
            self.stats.cpu_by_topic[topic] = self.stats.cpu_by_topic.get(topic, 0.0) + time.thread_time() - c0

    # -- per tick ---------------------------------------------------------------------------
    def step(self) -> None:
        """Record what is new at the robot's current time (call once per tick; never blocks)."""
        if self._closed:
            return
        c0 = time.thread_time()
        now = float(self.robot.clock())
        c = self.config
        if not self._static_sent:
            self._static_sent = True
            self._guarded("/tf_static", lambda: self._emit("/tf_static", tf_msg(
                [_transform(now, "map", "odom", (0, 0, 0), _quat_yaw(0.0))]), now))
        frame = self.robot.camera_frame()
        if frame is not None and frame.stamp > self._last_frame and self._due("camera", frame.stamp, c.camera_hz):
            self._last_frame = frame.stamp
            self._guarded("/camera/image_raw/compressed", lambda: self._camera(frame))
        scan = self.robot.scan()
        if scan is not None and scan.stamp > self._last_scan and self._due("scan", scan.stamp, c.scan_hz):
            self._last_scan = scan.stamp
            self._guarded("/scan", lambda: self._emit("/scan", scan_msg(scan), scan.stamp))
        if self._due("odom", now, c.odom_hz):
            self._guarded("/odom", lambda: self._odom(now))
        if self._due("map", now, c.map_hz):
            self._guarded("/map", lambda: self._map(now))
        if self._due("landmarks", now, c.landmarks_hz):
            if self.bank is not None:
                self._guarded("/landmarks", lambda: self._landmarks(now))
            self._guarded("/landmarks", lambda: self._plan(now))
        if self.root is not None and self._due("tree", now, c.tree_hz):
            self._guarded("/tree", lambda: self._tree(now))
        if self._tf:  # the base and camera transforms of this tick in one message
            tfs, self._tf = self._tf, []
            self._guarded("/tf", lambda: self._emit("/tf", tf_msg(tfs), now))
        if self.log is not None:
            self._guarded("/episode/log", self._log_records)
        self.stats.cpu_s += time.thread_time() - c0

    def _camera(self, frame: Any) -> None:
        import cv2

        ok, jpg = cv2.imencode(".jpg", cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGR),
                               [int(cv2.IMWRITE_JPEG_QUALITY), int(self.config.jpeg_quality)])
        if not ok:
            raise RecordError("JPEG encoding failed")
        self._emit("/camera/image_raw/compressed", compressed_image_msg(frame.stamp, "camera_optical", "jpeg",
                                                                       jpg.tobytes()), frame.stamp)
        # CameraInfo is the same every frame: serialised once, then only the stamp is written in.
        key = (frame.width, frame.height, tuple(frame.intrinsics))
        if self._info_cache is None or self._info_cache[0] != key:
            self._info_cache = (key, bytearray(serialize(camera_info_msg(frame), TOPICS["/camera/camera_info"])))
        raw = self._info_cache[1]
        sec = math.floor(frame.stamp)
        struct.pack_into("<iI", raw, 4, int(sec), int(round((frame.stamp - sec) * 1e9)) % 1_000_000_000)
        self._emit_raw("/camera/camera_info", bytes(raw), frame.stamp)
        # The camera in the base frame: the robot's pose estimate undone from the frame's map pose.
        pose = self.robot.pose()
        cy, sy = math.cos(pose.yaw), math.sin(pose.yaw)
        world_T_base = np.array([[cy, -sy, 0, pose.x], [sy, cy, 0, pose.y], [0, 0, 1, 0], [0, 0, 0, 1]])
        base_T_cam = np.linalg.inv(world_T_base) @ np.asarray(frame.world_T_cam, dtype=float)
        self._tf.append(_transform(frame.stamp, "base_link", "camera_optical", base_T_cam[:3, 3],
                                   _quat_matrix(base_T_cam[:3, :3])))

    def _odom(self, now: float) -> None:
        pose = self.robot.pose()
        self._emit("/odom", odometry_msg(pose, now), now)
        self._tf.append(_transform(now, "odom", "base_link", (pose.x, pose.y, 0.0), _quat_yaw(pose.yaw)))
        if self.truth is not None:
            self._emit("/ground_truth/pose", pose_stamped_msg(self.truth(), now), now)

    def _map(self, now: float) -> None:
        grid = self.robot.occupancy()
        key = (float(grid.stamp), id(grid.data))
        if key == self._last_map:
            return
        self._last_map = key
        self._emit("/map", occupancy_msg(grid, now), now)

    def _landmarks(self, now: float) -> None:
        floor = self.robot.floor()
        items = [lm for lm in self.bank.objects(floor=floor)] + list(self.bank.frontiers)
        sig = tuple((lm.id, lm.visited, len(lm.info), round(lm.position[0], 1), round(lm.position[1], 1))
                    for lm in items)
        if sig == self._last_landmarks and now < self._landmarks_keepalive:
            return  # unchanged: sent again every 5 s so a player that seeks finds the set
        self._last_landmarks = sig
        self._landmarks_keepalive = now + 5.0
        self._emit("/landmarks", markers_msg(items, now), now)

    def _plan(self, now: float) -> None:
        status = self.robot.navigation_status()
        path = list(getattr(status, "path", []) or [])
        if path:
            self._emit("/plan", path_msg(path, now), now)

    def _tree(self, now: float) -> None:
        import py_trees

        if self._tree_nodes is None:
            self._tree_nodes = list(self.root.iterate())
        sig = tuple(n.status for n in self._tree_nodes)
        if sig == self._last_tree and now < self._tree_keepalive:
            return
        self._tree_keepalive = now + 5.0  # a snapshot at least every 5 s, so a seek finds a recent one
        text = py_trees.display.unicode_tree(self.root, show_status=True)
        self._tree_nodes = list(self.root.iterate())  # a subtree may have been swapped in: walk it again
        self._last_tree = tuple(n.status for n in self._tree_nodes)
        self._emit("/tree", string_msg(text), now)

    def _log_records(self) -> None:
        records = self.log.records
        while self._log_index < len(records):
            rec = records[self._log_index]
            self._log_index += 1
            t = float(rec.get("t", 0.0))
            kind = rec.get("kind")
            if kind == "decision":
                self._decision(rec, t)
            elif kind == "dialogue":
                who = "robot" if rec.get("speaker") == "robot" else "person"
                self._emit("/speech", string_msg(f"{who}: {rec.get('text') or '(no answer)'}"), t)
            self._emit("/episode/log", string_msg(json.dumps(rec)), t)

    def _decision(self, rec: dict[str, Any], t: float) -> None:
        summary = {k: rec.get(k) for k in ("n", "target", "index", "landmark", "category", "position", "reasoning",
                                           "backend")}
        self._emit("/decisions", string_msg(json.dumps(summary)), t)
        image = rec.get("image")
        if image and Path(image).is_file():
            self._emit("/decision_map", compressed_image_msg(t, "decision_map", "png", Path(image).read_bytes()), t)

    def close(self) -> None:
        """Record what is left in the log and close every sink."""
        if self._closed:
            return
        c0 = time.thread_time()
        try:
            now = float(self.robot.clock())
        except Exception:  # noqa: BLE001 - a robot that cannot tell the time: no final map
            now = None
        if now is not None:
            self._guarded("/map", lambda: self._map(now))  # the map as the episode ended
        if self.log is not None:
            self._guarded("/episode/log", self._log_records)
        self._closed = True
        for s in self.sinks:
            s.close()
        self.stats.cpu_s += time.thread_time() - c0


def open_recorder(mode: str, out_dir: Path, robot: Any, *, bank: Any = None, log: Any = None, root: Any = None,
                  truth: Callable[[], Any] | None = None, view_port: int | None = None,
                  config: RecordConfig | None = None) -> Recorder | None:
    """A recorder for ``--record MODE`` (bag at ``out_dir/bag``) and/or ``--view`` (live server on ``view_port``).

    Returns:
        None when ``mode`` is ``none`` and no view is asked for.

    Raises:
        RecordError: an unknown mode or an existing bag folder.
        reasonnav.live.LiveViewError: the live server cannot start (port taken).
    """
    if mode not in RECORD_MODES:
        raise RecordError(f"--record must be one of {', '.join(RECORD_MODES)}, got {mode!r}")
    sinks: list[Any] = []
    if mode != "none":
        sinks.append(BagSink(Path(out_dir) / "bag"))
    if view_port is not None:
        from reasonnav.live import LiveView

        try:
            sinks.append(LiveView(port=view_port))
        except Exception:
            for s in sinks:
                s.close()
            raise
    if not sinks:
        return None
    return Recorder(sinks, robot, bank=bank, log=log, root=root, truth=truth, config=config)


def finish_recording(recorder: Recorder | None, mode: str, success: bool, out_dir: Path,
                     log: Any = None) -> dict[str, Any]:
    """Close ``recorder``; with mode ``failures`` a successful episode's bag is deleted.

    Returns:
        What to put in the episode's summary: ``bag`` (path or None), ``messages``, ``cpu_s``,
        ``errors`` (empty when all went well), ``kept`` (False when the bag was dropped).
    """
    if recorder is None:
        return {}
    recorder.close()
    bag = Path(out_dir) / "bag"
    kept = bag.exists()
    if mode == "failures" and success and kept:
        shutil.rmtree(bag, ignore_errors=True)
        kept = False
    info = {"bag": str(bag) if kept else None, "messages": sum(recorder.stats.counts.values()),
            "cpu_s": round(recorder.stats.cpu_s, 3), "errors": list(recorder.stats.errors), "kept": kept,
            "mode": mode, "cpu_by_topic": {k: round(v, 3) for k, v in sorted(recorder.stats.cpu_by_topic.items(),
                                                                             key=lambda kv: -kv[1])}}
    if log is not None:
        log.write("recording", **info)
    return info


# -- what recording costs --------------------------------------------------------------------
def _cpu() -> float:
    import resource

    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_utime + ru.ru_stime


def measure_overhead(world: str = "hospital", goal: str = "3027", time_limit: float = 60.0, repeats: int = 2,
                     out_dir: Path = Path("runs/record-bench"),
                     printer: Callable[[str], None] = print) -> dict[str, Any]:
    """CPU time of the same seeded episode with recording off and on (``getrusage``, this process).

    A short warm-up episode runs first (JIT compilation, caches); then off / on alternate
    ``repeats`` times. Returns the medians and the overhead ``on / off - 1``.
    """
    import statistics

    from reasonnav.episode import EpisodeConfig, run_episode

    def one(record: str, tag: str, limit: float) -> tuple[float, Any]:
        folder = Path(out_dir) / tag
        if folder.exists():
            shutil.rmtree(folder)
        c0 = _cpu()
        res = run_episode(EpisodeConfig(world=world, goal=goal, time_limit=limit, out_dir=folder, record=record,
                                        progress=False))
        return _cpu() - c0, res

    one("none", "warmup", min(10.0, time_limit))
    off, on, rec_cpu, messages = [], [], [], 0
    for i in range(repeats):
        c, _ = one("none", f"off-{i}", time_limit)
        off.append(c)
        c, res = one("bag", f"on-{i}", time_limit)
        on.append(c)
        rec_cpu.append(float(res.recording.get("cpu_s", 0.0)))
        messages = int(res.recording.get("messages", 0))
        printer(f"run {i}: off {off[-1]:.2f} s CPU, on {on[-1]:.2f} s CPU (recorder's own {rec_cpu[-1]:.2f} s, "
                f"{messages} messages)")
    m_off, m_on = statistics.median(off), statistics.median(on)
    out = {"cpu_off_s": round(m_off, 3), "cpu_on_s": round(m_on, 3), "overhead": round(m_on / m_off - 1.0, 4),
           "recorder_cpu_s": round(statistics.median(rec_cpu), 3),
           "recorder_share": round(statistics.median(rec_cpu) / m_on, 4), "messages": messages}
    printer(f"median CPU: off {m_off:.2f} s, on {m_on:.2f} s: overhead {100 * out['overhead']:+.1f} % "
            f"(recorder's own thread time {100 * out['recorder_share']:.1f} % of the recorded episode)")
    return out


def render_bag_preview(bag: str | Path, png: str | Path, at: float | None = None) -> Path:
    """A picture drawn from a bag's messages alone (read with rosbags, not this module's writer).

    Left: the last /map before ``at`` (robot seconds; None: the end) with the /odom path, the
    /ground_truth/pose path, the /scan at that time and the /landmarks labels; right: the camera
    frame and the decider's last /decision_map. What Foxglove's 3D and Image panels show.
    """
    import cv2
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from rosbags.highlevel import AnyReader

    last: dict[str, Any] = {}
    odom: list[tuple[float, float]] = []
    truth: list[tuple[float, float]] = []
    limit = None if at is None else int(at * 1e9)
    with AnyReader([Path(bag)]) as reader:
        for conn, stamp, raw in reader.messages():
            if limit is not None and stamp > limit:
                break
            if conn.topic not in ("/map", "/odom", "/ground_truth/pose", "/scan", "/landmarks",
                                  "/camera/image_raw/compressed", "/decision_map", "/decisions"):
                continue
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == "/odom":
                odom.append((msg.pose.pose.position.x, msg.pose.pose.position.y))
            elif conn.topic == "/ground_truth/pose":
                truth.append((msg.pose.position.x, msg.pose.position.y))
            last[conn.topic] = msg
    fig = plt.figure(figsize=(13, 6))
    ax = fig.add_axes((0.02, 0.05, 0.56, 0.9))
    grid = last.get("/map")
    if grid is not None:
        info = grid.info
        data = np.asarray(grid.data, dtype=np.int16).reshape(info.height, info.width)
        img = np.where(data < 0, 0.6, 1.0 - data / 100.0)
        x0, y0 = info.origin.position.x, info.origin.position.y
        ax.imshow(img, cmap="gray", vmin=0, vmax=1, origin="lower",
                  extent=(x0, x0 + info.width * info.resolution, y0, y0 + info.height * info.resolution))
    if truth:
        ax.plot(*zip(*truth, strict=False), color="#999", lw=1.5, ls="--", label="/ground_truth/pose")
    if odom:
        ax.plot(*zip(*odom, strict=False), color="#1a73e8", lw=2, label="/odom")
        scan = last.get("/scan")
        if scan is not None:
            ox, oy = odom[-1]
            q = last["/odom"].pose.pose.orientation
            yaw = 2 * math.atan2(q.z, q.w)
            r = np.asarray(scan.ranges, dtype=float)
            a = scan.angle_min + np.arange(r.size) * scan.angle_increment + yaw
            ok = np.isfinite(r)
            ax.scatter(ox + r[ok] * np.cos(a[ok]), oy + r[ok] * np.sin(a[ok]), s=2, color="#e8710a", label="/scan")
    for m in getattr(last.get("/landmarks"), "markers", []):
        if m.type == 9 and m.text:  # TEXT_VIEW_FACING
            ax.text(m.pose.position.x, m.pose.position.y, m.text.split(" ")[0], fontsize=6, color="#6a1b9a")
        elif m.type == 7 and m.points:  # SPHERE_LIST
            ax.scatter([p.x for p in m.points], [p.y for p in m.points], s=18, color=(m.color.r, m.color.g, m.color.b),
                       alpha=m.color.a)
    if odom:
        xs, ys = zip(*(odom + truth), strict=False)
        ax.set_xlim(min(xs) - 12, max(xs) + 12)
        ax.set_ylim(min(ys) - 12, max(ys) + 12)
    ax.set_aspect("equal")
    ax.legend(loc="lower left", fontsize=8)
    ax.set_title(f"{Path(bag).name}: /map, /odom, /scan, /landmarks", fontsize=10)
    for k, (topic, title) in enumerate((("/camera/image_raw/compressed", "/camera/image_raw/compressed"),
                                        ("/decision_map", "/decision_map (the image the decider saw)"))):
        msg = last.get(topic)
        axi = fig.add_axes((0.60, 0.52 - 0.47 * k, 0.38, 0.43))
        axi.axis("off")
        axi.set_title(title, fontsize=9)
        if msg is not None:
            frame = cv2.imdecode(np.asarray(msg.data, dtype=np.uint8), cv2.IMREAD_COLOR)
            axi.imshow(frame[:, :, ::-1])
    dec = last.get("/decisions")
    if dec is not None:
        d = json.loads(dec.data)
        fig.text(0.02, 0.005, f"/decisions: decision {d.get('n')} -> {d.get('landmark')} ({d.get('backend')}): "
                 f"{str(d.get('reasoning', ''))[:150]}", fontsize=7)
    png = Path(png)
    fig.savefig(png, dpi=100)
    plt.close(fig)
    return png


def main(argv: list[str] | None = None) -> int:
    """``python -m reasonnav.record bench``: what recording costs, CPU time with recording off vs on."""
    import argparse

    p = argparse.ArgumentParser(prog="python -m reasonnav.record",
                                description="Measure recording's CPU cost: the same seeded episode with --record "
                                "none and --record bag, getrusage CPU time, medians of alternating runs.")
    p.add_argument("what", choices=["bench", "preview"], help="bench: CPU cost; preview BAG PNG: a picture of a bag")
    p.add_argument("paths", nargs="*", help="with preview: the bag folder and the PNG to write")
    p.add_argument("--at", type=float, help="with preview: robot seconds to draw (default: the end)")
    p.add_argument("--world", default="hospital")
    p.add_argument("--goal", default="3027")
    p.add_argument("--time-limit", type=float, default=60.0, help="robot seconds per episode (default: 60)")
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--out", default="runs/record-bench")
    args = p.parse_args(argv)
    if args.what == "preview":
        if len(args.paths) != 2:
            p.error("preview needs BAG_FOLDER OUT.png")
        print(render_bag_preview(args.paths[0], args.paths[1], args.at))
        return 0
    measure_overhead(args.world, args.goal, args.time_limit, args.repeats, Path(args.out))
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main())
