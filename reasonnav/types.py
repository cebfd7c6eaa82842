"""Plain data types shared by every subsystem.

Frames and units (REP 103): the map frame is x East, y North, z up, metres; yaw is radians
counter-clockwise from East. Camera frames use the OpenCV optical convention (x right, y down,
z forward). Times are seconds on the Robot's clock (simulated time in pybullet).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np


def wrap_angle(angle: float) -> float:
    """Wrap an angle to [-pi, pi).

    Args:
        angle: radians.

    Returns:
        The same direction in [-pi, pi).
    """
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class Pose2D:
    """A planar pose in the map frame.

    Attributes:
        x: metres East.
        y: metres North.
        yaw: radians, counter-clockwise from East.
    """

    x: float
    y: float
    yaw: float = 0.0

    def distance_to(self, other: Pose2D | tuple[float, float]) -> float:
        """Euclidean distance in metres to another pose or (x, y) point."""
        ox, oy = (other.x, other.y) if isinstance(other, Pose2D) else other
        return math.hypot(self.x - ox, self.y - oy)

    def as_tuple(self) -> tuple[float, float, float]:
        """Return (x, y, yaw)."""
        return (self.x, self.y, self.yaw)


@dataclass
class CameraFrame:
    """One RGB-D frame from the pan-tilt camera.

    Attributes:
        rgb: HxWx3 uint8 image.
        depth: HxW float32 metric depth along the optical axis (metres); inf where nothing was hit.
        intrinsics: (fx, fy, cx, cy) in pixels.
        world_T_cam: 4x4 homogeneous transform from the optical camera frame to the map frame
            (z is height above the floor).
        stamp: robot-clock time of capture, seconds.
        segmentation: HxW int32 body-id image from the renderer (simulator only; -1 is background).
        floor: the building floor the frame was taken on.
    """

    rgb: np.ndarray
    depth: np.ndarray
    intrinsics: tuple[float, float, float, float]
    world_T_cam: np.ndarray
    stamp: float
    segmentation: np.ndarray | None = None
    floor: int = 0

    @property
    def width(self) -> int:
        """Image width in pixels."""
        return int(self.rgb.shape[1])

    @property
    def height(self) -> int:
        """Image height in pixels."""
        return int(self.rgb.shape[0])

    def unproject(self, u: float, v: float, depth: float | None = None) -> np.ndarray:
        """Unproject pixel (u, v) with its depth into a map-frame 3D point.

        Args:
            u: column, pixels.
            v: row, pixels.
            depth: metres along the optical axis; read from the depth image when omitted.

        Returns:
            A (3,) array in the map frame, metres.
        """
        fx, fy, cx, cy = self.intrinsics
        if depth is None:
            iu = int(np.clip(round(u), 0, self.width - 1))
            iv = int(np.clip(round(v), 0, self.height - 1))
            depth = float(self.depth[iv, iu])
        p_cam = np.array([(u - cx) / fx * depth, (v - cy) / fy * depth, depth, 1.0])
        return (self.world_T_cam @ p_cam)[:3]


@dataclass
class LaserScan:
    """A planar lidar scan, as sensor_msgs/LaserScan.

    Attributes:
        angle_min: radians, relative to the robot's heading.
        angle_increment: radians between rays.
        ranges: float32 array, metres; inf where no return within range_max.
        range_max: metres.
        pose: robot pose in the map frame when the scan was taken.
        stamp: robot-clock seconds.
    """

    angle_min: float
    angle_increment: float
    ranges: np.ndarray
    range_max: float
    pose: Pose2D
    stamp: float


@dataclass
class OccupancyGrid:
    """A 2D occupancy grid, as nav_msgs/OccupancyGrid.

    Row i, column j is the cell whose lower-left corner is origin + (j, i) * resolution, so
    row 0 is the southern edge (flip vertically to draw North up).

    Attributes:
        data: HxW int8; -1 unknown, 0 free ... 100 occupied.
        resolution: metres per cell.
        origin: (x, y) of the lower-left corner of cell (0, 0) in the map frame, metres.
        stamp: robot-clock seconds.
    """

    data: np.ndarray
    resolution: float
    origin: tuple[float, float]
    stamp: float = 0.0

    FREE_THRESHOLD: ClassVar[int] = 25
    OCCUPIED_THRESHOLD: ClassVar[int] = 65

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols)."""
        return (int(self.data.shape[0]), int(self.data.shape[1]))

    def world_to_cell(self, x: float, y: float) -> tuple[int, int]:
        """Map-frame metres to (row, col); may lie outside the grid."""
        col = int(math.floor((x - self.origin[0]) / self.resolution))
        row = int(math.floor((y - self.origin[1]) / self.resolution))
        return row, col

    def cell_to_world(self, row: int, col: int) -> tuple[float, float]:
        """(row, col) to the map-frame centre of that cell, metres."""
        return (
            self.origin[0] + (col + 0.5) * self.resolution,
            self.origin[1] + (row + 0.5) * self.resolution,
        )

    def in_bounds(self, row: int, col: int) -> bool:
        """Whether (row, col) lies inside the grid."""
        return 0 <= row < self.data.shape[0] and 0 <= col < self.data.shape[1]

    def free_mask(self) -> np.ndarray:
        """Boolean mask of known-free cells."""
        return (self.data >= 0) & (self.data < self.FREE_THRESHOLD)

    def occupied_mask(self) -> np.ndarray:
        """Boolean mask of occupied cells."""
        return self.data >= self.OCCUPIED_THRESHOLD

    def unknown_mask(self) -> np.ndarray:
        """Boolean mask of never-observed cells."""
        return self.data < 0


class NavState(enum.Enum):
    """State of an asynchronous base motion (navigate_to or rotate)."""

    IDLE = "idle"
    ACTIVE = "active"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    CANCELED = "canceled"


@dataclass
class NavStatus:
    """Result of polling an asynchronous base motion.

    Attributes:
        state: where the motion is.
        reason: why it failed ("no path", "blocked", "timeout", "stuck"...), empty otherwise.
        goal: the goal being pursued, if any.
        path: the current planned path as (x, y) map-frame points.
    """

    state: NavState
    reason: str = ""
    goal: Pose2D | None = None
    path: list[tuple[float, float]] = field(default_factory=list)

    @property
    def done(self) -> bool:
        """True once the motion has ended, however it ended."""
        return self.state in (NavState.SUCCEEDED, NavState.FAILED, NavState.CANCELED)


def matrix_to_quaternion(r: np.ndarray) -> tuple[float, float, float, float]:
    """A 3x3 rotation matrix as a unit quaternion (x, y, z, w) (Shepperd's method)."""
    m = np.asarray(r, dtype=float)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        w, x, y, z = 0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        w, x, y, z = (m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s
    elif m[1, 1] > m[2, 2]:
        s = math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        w, x, y, z = (m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s
    else:
        s = math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        w, x, y, z = (m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s
    return (x, y, z, w)
