"""Conversions between ROS 2 ``common_interfaces`` messages and reasonnav's plain types.

Only message types from common_interfaces (std_msgs, geometry_msgs, nav_msgs, sensor_msgs,
visualization_msgs) plus builtin_interfaces / rosgraph_msgs / action_msgs are used, so the bridge
installs from pip alone: no cv_bridge, no tf2, no nav2_msgs.

Conventions:
    * nav_msgs/OccupancyGrid stores rows starting at the map origin (the lower-left cell when
      the origin has no rotation), row-major, so ``data.reshape(height, width)`` is exactly
      reasonnav's grid (row 0 = south). No flip in either direction.
    * Quaternions are (x, y, z, w); a planar yaw is a rotation about z.
    * Images: ``rgb8`` / ``bgr8`` / ``rgba8`` / ``bgra8`` / ``mono8`` colour, ``32FC1`` depth in
      metres, ``16UC1`` depth in millimetres (0 = no return -> inf), ``32SC1`` segmentation.
"""

from __future__ import annotations

import math
import uuid

import numpy as np
from builtin_interfaces.msg import Time as TimeMsg
from geometry_msgs.msg import Pose, PoseStamped, Quaternion
from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg
from sensor_msgs.msg import CameraInfo, Image
from sensor_msgs.msg import LaserScan as LaserScanMsg

from reasonnav.types import LaserScan, OccupancyGrid, Pose2D, matrix_to_quaternion, wrap_angle


class RosConversionError(ValueError):
    """A ROS message could not be converted (unsupported encoding, wrong size, bad header)."""


# -- time -------------------------------------------------------------------------------------
def stamp_to_sec(stamp: TimeMsg) -> float:
    """builtin_interfaces/Time to seconds (float)."""
    return float(stamp.sec) + float(stamp.nanosec) * 1e-9


def sec_to_stamp(t: float) -> TimeMsg:
    """Seconds (float, >= 0) to builtin_interfaces/Time."""
    if t < 0.0 or not math.isfinite(t):
        raise RosConversionError(f"cannot stamp a message with time {t!r} s (must be finite and >= 0)")
    ns = int(round(t * 1e9))
    msg = TimeMsg()
    msg.sec = ns // 1_000_000_000
    msg.nanosec = ns % 1_000_000_000
    return msg


# -- rotations --------------------------------------------------------------------------------
def yaw_to_quaternion(yaw: float) -> Quaternion:
    """A rotation of ``yaw`` radians about z as a geometry_msgs/Quaternion."""
    q = Quaternion()
    q.x = 0.0
    q.y = 0.0
    q.z = math.sin(yaw / 2.0)
    q.w = math.cos(yaw / 2.0)
    return q


def quaternion_to_yaw(q: Quaternion) -> float:
    """The heading (radians CCW about z, in [-pi, pi)) of a quaternion; roll and pitch are ignored."""
    siny = 2.0 * (q.w * q.z + q.x * q.y)
    cosy = 1.0 - 2.0 * (q.y * q.y + q.z * q.z)
    return wrap_angle(math.atan2(siny, cosy))


def quaternion_to_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    """A unit quaternion (x, y, z, w) as a 3x3 rotation matrix."""
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if n < 1e-12:
        raise RosConversionError("zero-length quaternion")
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


# -- poses ------------------------------------------------------------------------------------
def pose_to_pose2d(pose: Pose) -> Pose2D:
    """geometry_msgs/Pose (3D) to a planar Pose2D (x, y, yaw)."""
    return Pose2D(float(pose.position.x), float(pose.position.y), quaternion_to_yaw(pose.orientation))


def pose2d_to_pose(p: Pose2D) -> Pose:
    """Planar Pose2D to geometry_msgs/Pose (z = 0)."""
    msg = Pose()
    msg.position.x = float(p.x)
    msg.position.y = float(p.y)
    msg.position.z = 0.0
    msg.orientation = yaw_to_quaternion(p.yaw)
    return msg


def pose2d_to_pose_stamped(p: Pose2D, frame_id: str, stamp: float) -> PoseStamped:
    """Planar Pose2D to geometry_msgs/PoseStamped in ``frame_id`` at ``stamp`` seconds."""
    msg = PoseStamped()
    msg.header.frame_id = frame_id
    msg.header.stamp = sec_to_stamp(stamp)
    msg.pose = pose2d_to_pose(p)
    return msg


def matrix_to_pose(t: np.ndarray) -> Pose:
    """A 4x4 homogeneous transform to geometry_msgs/Pose."""
    t = np.asarray(t, dtype=float)
    if t.shape != (4, 4):
        raise RosConversionError(f"expected a 4x4 transform, got shape {t.shape}")
    msg = Pose()
    msg.position.x, msg.position.y, msg.position.z = (float(v) for v in t[:3, 3])
    qx, qy, qz, qw = matrix_to_quaternion(t[:3, :3])
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = qx, qy, qz, qw
    return msg


def pose_to_matrix(pose: Pose) -> np.ndarray:
    """geometry_msgs/Pose to a 4x4 homogeneous transform."""
    t = np.eye(4)
    o = pose.orientation
    t[:3, :3] = quaternion_to_matrix(o.x, o.y, o.z, o.w)
    t[:3, 3] = (pose.position.x, pose.position.y, pose.position.z)
    return t


def compose(a: Pose2D, b: Pose2D) -> Pose2D:
    """SE(2) composition a * b (b expressed in a's frame)."""
    c, s = math.cos(a.yaw), math.sin(a.yaw)
    return Pose2D(a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, wrap_angle(a.yaw + b.yaw))


def inverse(a: Pose2D) -> Pose2D:
    """SE(2) inverse of ``a``."""
    c, s = math.cos(a.yaw), math.sin(a.yaw)
    return Pose2D(-c * a.x - s * a.y, s * a.x - c * a.y, wrap_angle(-a.yaw))


# -- occupancy grids --------------------------------------------------------------------------
def occupancy_from_msg(msg: OccupancyGridMsg, stamp: float | None = None) -> OccupancyGrid:
    """nav_msgs/OccupancyGrid to reasonnav's OccupancyGrid (row 0 = south, no flip).

    Args:
        msg: the map message (slam_toolbox's /map). Its origin must have no rotation beyond
            1e-3 rad (slam_toolbox and map_server always publish an axis-aligned origin).
        stamp: robot-clock seconds to store; the header stamp when omitted.

    Raises:
        RosConversionError: data length does not match width x height, or a rotated origin.
    """
    w, h = int(msg.info.width), int(msg.info.height)
    data = _as_array(msg.data, np.int8)
    if data.size != w * h:
        raise RosConversionError(f"OccupancyGrid data has {data.size} cells, expected width*height = {w}*{h}")
    if w == 0 or h == 0:
        raise RosConversionError("OccupancyGrid is empty (width or height is 0)")
    yaw = quaternion_to_yaw(msg.info.origin.orientation)
    if abs(yaw) > 1e-3:
        raise RosConversionError(
            f"OccupancyGrid origin is rotated by {yaw:.4f} rad; only axis-aligned maps are supported")
    res = float(msg.info.resolution)
    if not res > 0.0:
        raise RosConversionError(f"OccupancyGrid resolution must be > 0, got {res}")
    return OccupancyGrid(
        data=data.reshape(h, w).copy(),
        resolution=res,
        origin=(float(msg.info.origin.position.x), float(msg.info.origin.position.y)),
        stamp=stamp_to_sec(msg.header.stamp) if stamp is None else float(stamp),
    )


def occupancy_to_msg(grid: OccupancyGrid, frame_id: str = "map", stamp: float | None = None) -> OccupancyGridMsg:
    """Reasonnav's OccupancyGrid to nav_msgs/OccupancyGrid (row 0 = south, no flip)."""
    data = np.asarray(grid.data)
    if data.ndim != 2:
        raise RosConversionError(f"occupancy data must be 2D, got shape {data.shape}")
    msg = OccupancyGridMsg()
    t = grid.stamp if stamp is None else stamp
    msg.header.frame_id = frame_id
    msg.header.stamp = sec_to_stamp(t)
    msg.info.map_load_time = sec_to_stamp(t)
    msg.info.resolution = float(grid.resolution)
    msg.info.height, msg.info.width = (int(v) for v in data.shape)
    msg.info.origin.position.x = float(grid.origin[0])
    msg.info.origin.position.y = float(grid.origin[1])
    msg.info.origin.orientation.w = 1.0
    # array('b') from a contiguous int8 buffer: far faster than a Python list for big maps.
    msg.data = np.clip(data, -1, 100).astype(np.int8).ravel().tobytes()
    return msg


# -- images -----------------------------------------------------------------------------------
_COLOUR = {"rgb8": (3, False), "bgr8": (3, True), "rgba8": (4, False), "bgra8": (4, True), "mono8": (1, False)}


def _as_array(data: object, dtype: type) -> np.ndarray:
    # rclpy hands out array.array for primitive sequences; frombuffer avoids a per-element copy.
    try:
        return np.frombuffer(data, dtype=dtype)  # type: ignore[call-overload]
    except TypeError:
        return np.asarray(data, dtype=dtype)


def _plane(msg: Image, dtype: np.dtype, channels: int) -> np.ndarray:
    itemsize = np.dtype(dtype).itemsize
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    row_bytes = w * channels * itemsize
    if step < row_bytes:
        raise RosConversionError(f"Image step {step} < width*channels*itemsize = {row_bytes} ({msg.encoding})")
    buf = _as_array(msg.data, np.uint8)
    if buf.size < step * h:
        raise RosConversionError(f"Image data has {buf.size} bytes, expected step*height = {step * h}")
    rows = buf[: step * h].reshape(h, step)[:, :row_bytes]
    dt = np.dtype(dtype).newbyteorder(">" if msg.is_bigendian else "<")
    arr = np.ascontiguousarray(rows).view(dt).reshape(h, w, channels)
    return arr.astype(np.dtype(dtype), copy=False)


def image_to_rgb(msg: Image) -> np.ndarray:
    """sensor_msgs/Image colour (rgb8, bgr8, rgba8, bgra8, mono8) to an HxWx3 uint8 RGB array."""
    enc = msg.encoding.lower()
    if enc not in _COLOUR:
        raise RosConversionError(f"unsupported colour encoding {msg.encoding!r} (use one of {sorted(_COLOUR)})")
    channels, bgr = _COLOUR[enc]
    arr = _plane(msg, np.uint8, channels)
    if channels == 1:
        return np.repeat(arr, 3, axis=2)
    arr = arr[:, :, :3]
    if bgr:
        arr = arr[:, :, ::-1]
    return np.ascontiguousarray(arr)


def image_to_depth(msg: Image) -> np.ndarray:
    """sensor_msgs/Image depth to HxW float32 metres: ``32FC1`` (metres) or ``16UC1`` (millimetres).

    Zero, negative and NaN depths (no return) become inf, as in reasonnav's CameraFrame.
    """
    enc = msg.encoding.upper()
    if enc == "32FC1":
        d = _plane(msg, np.float32, 1)[:, :, 0].astype(np.float32, copy=True)
    elif enc in ("16UC1", "MONO16"):
        d = _plane(msg, np.uint16, 1)[:, :, 0].astype(np.float32) * np.float32(1e-3)
    else:
        raise RosConversionError(f"unsupported depth encoding {msg.encoding!r} (use 32FC1 metres or 16UC1 mm)")
    bad = ~np.isfinite(d) | (d <= 0.0)
    d[bad] = np.inf
    return d


def image_to_segmentation(msg: Image) -> np.ndarray:
    """sensor_msgs/Image ``32SC1`` (body ids, -1 background) to HxW int32."""
    if msg.encoding.upper() != "32SC1":
        raise RosConversionError(f"segmentation must be 32SC1, got {msg.encoding!r}")
    return _plane(msg, np.int32, 1)[:, :, 0].copy()


def _image(arr: np.ndarray, encoding: str, frame_id: str, stamp: float) -> Image:
    msg = Image()
    msg.header.frame_id = frame_id
    msg.header.stamp = sec_to_stamp(stamp)
    msg.height, msg.width = int(arr.shape[0]), int(arr.shape[1])
    msg.encoding = encoding
    msg.is_bigendian = 0
    arr = np.ascontiguousarray(arr)
    msg.step = int(arr.strides[0])
    msg.data = arr.tobytes()
    return msg


def rgb_to_image(rgb: np.ndarray, frame_id: str = "camera_optical", stamp: float = 0.0,
                 encoding: str = "rgb8") -> Image:
    """HxWx3 uint8 RGB to sensor_msgs/Image (``rgb8`` or ``bgr8``)."""
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise RosConversionError(f"expected an HxWx3 uint8 RGB image, got {rgb.shape} {rgb.dtype}")
    if encoding == "bgr8":
        rgb = rgb[:, :, ::-1]
    elif encoding != "rgb8":
        raise RosConversionError(f"colour images are published as rgb8 or bgr8, not {encoding!r}")
    return _image(rgb, encoding, frame_id, stamp)


def depth_to_image(depth: np.ndarray, frame_id: str = "camera_optical", stamp: float = 0.0,
                   encoding: str = "32FC1") -> Image:
    """HxW metres to sensor_msgs/Image ``32FC1`` (inf kept) or ``16UC1`` (mm, 0 = no return)."""
    depth = np.asarray(depth, dtype=np.float32)
    if depth.ndim != 2:
        raise RosConversionError(f"expected an HxW depth image, got shape {depth.shape}")
    if encoding == "32FC1":
        return _image(depth.astype("<f4"), encoding, frame_id, stamp)
    if encoding == "16UC1":
        mm = np.where(np.isfinite(depth) & (depth > 0), np.round(depth * 1000.0), 0.0)
        return _image(np.clip(mm, 0, 65535).astype("<u2"), encoding, frame_id, stamp)
    raise RosConversionError(f"depth images are published as 32FC1 or 16UC1, not {encoding!r}")


def segmentation_to_image(seg: np.ndarray, frame_id: str = "camera_optical", stamp: float = 0.0) -> Image:
    """HxW int32 body-id image to sensor_msgs/Image ``32SC1``."""
    seg = np.asarray(seg)
    if seg.ndim != 2:
        raise RosConversionError(f"expected an HxW segmentation image, got shape {seg.shape}")
    return _image(seg.astype("<i4"), "32SC1", frame_id, stamp)


def camera_info_intrinsics(msg: CameraInfo) -> tuple[float, float, float, float]:
    """(fx, fy, cx, cy) pixels from sensor_msgs/CameraInfo's K matrix."""
    k = list(msg.k)
    if len(k) != 9 or k[0] <= 0 or k[4] <= 0:
        raise RosConversionError(f"CameraInfo K is not a valid camera matrix: {k}")
    return (float(k[0]), float(k[4]), float(k[2]), float(k[5]))


def camera_info_msg(intrinsics: tuple[float, float, float, float], width: int, height: int,
                    frame_id: str = "camera_optical", stamp: float = 0.0) -> CameraInfo:
    """A pinhole, distortion-free sensor_msgs/CameraInfo for (fx, fy, cx, cy)."""
    fx, fy, cx, cy = (float(v) for v in intrinsics)
    msg = CameraInfo()
    msg.header.frame_id = frame_id
    msg.header.stamp = sec_to_stamp(stamp)
    msg.width, msg.height = int(width), int(height)
    msg.distortion_model = "plumb_bob"
    msg.d = [0.0] * 5
    msg.k = [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]
    msg.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    msg.p = [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return msg


def scale_intrinsics(intrinsics: tuple[float, float, float, float], sx: float, sy: float) -> tuple[float, ...]:
    """Intrinsics of the same camera after resizing the image by (sx, sy)."""
    fx, fy, cx, cy = intrinsics
    return (fx * sx, fy * sy, (cx + 0.5) * sx - 0.5, (cy + 0.5) * sy - 0.5)


# -- laser scans ------------------------------------------------------------------------------
def scan_from_msg(msg: LaserScanMsg, pose: Pose2D, stamp: float | None = None) -> LaserScan:
    """sensor_msgs/LaserScan to reasonnav's LaserScan.

    Readings outside [range_min, range_max] or NaN become inf (no return), as REP 117 says.

    Args:
        msg: the scan.
        pose: the robot's map-frame pose when the scan was taken.
        stamp: robot-clock seconds; the header stamp when omitted.
    """
    r = np.asarray(msg.ranges, dtype=np.float32).copy()
    bad = ~np.isfinite(r) | (r < msg.range_min) | (r > msg.range_max)
    r[bad] = np.inf
    return LaserScan(
        angle_min=float(msg.angle_min),
        angle_increment=float(msg.angle_increment),
        ranges=r,
        range_max=float(msg.range_max),
        pose=pose,
        stamp=stamp_to_sec(msg.header.stamp) if stamp is None else float(stamp),
    )


def scan_to_msg(scan: LaserScan, frame_id: str = "base_laser", range_min: float = 0.05,
                scan_time: float = 0.1) -> LaserScanMsg:
    """Reasonnav's LaserScan to sensor_msgs/LaserScan (inf kept for no return)."""
    r = np.asarray(scan.ranges, dtype=np.float32)
    msg = LaserScanMsg()
    msg.header.frame_id = frame_id
    msg.header.stamp = sec_to_stamp(scan.stamp)
    msg.angle_min = float(scan.angle_min)
    msg.angle_increment = float(scan.angle_increment)
    msg.angle_max = float(scan.angle_min + scan.angle_increment * max(len(r) - 1, 0))
    msg.time_increment = 0.0
    msg.scan_time = float(scan_time)
    msg.range_min = float(range_min)
    msg.range_max = float(scan.range_max)
    msg.ranges = r
    return msg


def new_goal_uuid() -> bytes:
    """16 random bytes for an action_msgs/GoalInfo id."""
    return uuid.uuid4().bytes
