"""Small geometry helpers: where to stand in front of a landmark, and where to point the head."""

from __future__ import annotations

import math

import numpy as np

from reasonnav.perception.landmarks import Landmark
from reasonnav.types import CameraFrame, OccupancyGrid, Pose2D, wrap_angle


def stand_off_pose(landmark: Landmark, robot: Pose2D, standoff: float) -> Pose2D:
    """A pose ``standoff`` metres in front of ``landmark``, facing it.

    Uses the landmark's face normal when known (in front = along the normal), else the point
    on the line from the landmark toward the robot.

    Args:
        landmark: the target.
        robot: the robot's current pose.
        standoff: metres.

    Returns:
        The pose (map frame), yaw facing the landmark.
    """
    x, y = landmark.xy
    if landmark.normal is not None:
        n = float(landmark.normal)
        return Pose2D(x + standoff * math.cos(n), y + standoff * math.sin(n), wrap_angle(n + math.pi))
    dx, dy = robot.x - x, robot.y - y
    d = math.hypot(dx, dy)
    if d < 1e-6:
        return Pose2D(robot.x, robot.y, robot.yaw)
    ux, uy = dx / d, dy / d
    s = min(standoff, d)
    return Pose2D(x + s * ux, y + s * uy, math.atan2(-uy, -ux))


def approach_pose(landmark: Landmark, robot: Pose2D, standoff: float) -> Pose2D:
    """Where to go for a landmark: its perceived approach pose, a frontier itself, or a stand-off pose."""
    if landmark.category == "frontier":
        x, y = landmark.xy
        return Pose2D(x, y, math.atan2(y - robot.y, x - robot.x))
    if landmark.approach is not None and standoff <= 0:
        return landmark.approach
    if landmark.approach is not None and landmark.normal is None:
        return landmark.approach
    return stand_off_pose(landmark, robot, standoff)


def camera_height(frame: CameraFrame | None, default: float = 1.4) -> float:
    """Height of the optical centre above the floor (metres) from a frame's pose."""
    if frame is None:
        return default
    return float(frame.world_T_cam[2, 3])


def pan_tilt_towards(robot: Pose2D, point: tuple[float, float, float], cam_height: float) -> tuple[float, float]:
    """Head angles that point the camera at a 3D map-frame point.

    Returns:
        (pan, tilt) radians: pan CCW from the base heading, tilt positive looking up.
    """
    dx, dy = point[0] - robot.x, point[1] - robot.y
    pan = wrap_angle(math.atan2(dy, dx) - robot.yaw)
    tilt = math.atan2(point[2] - cam_height, max(math.hypot(dx, dy), 1e-3))
    return pan, tilt


def project(frame: CameraFrame, point: tuple[float, float, float]) -> tuple[float, float, float] | None:
    """Project a map-frame point into the image.

    Returns:
        (u, v, z): pixel column, row and depth along the optical axis (metres), or None when the
        point is behind the camera.
    """
    cam_T_world = np.linalg.inv(frame.world_T_cam)
    p = cam_T_world @ np.array([point[0], point[1], point[2], 1.0])
    if p[2] <= 0.05:
        return None
    fx, fy, cx, cy = frame.intrinsics
    return (float(fx * p[0] / p[2] + cx), float(fy * p[1] / p[2] + cy), float(p[2]))


def crop_around(
    frame: CameraFrame, point: tuple[float, float, float], size: tuple[float, float], margin: float = 2.2
) -> np.ndarray | None:
    """Crop the RGB image around a 3D point's projection, sized from the object's metric size.

    Args:
        frame: the (full-resolution) frame.
        point: map-frame centre of the object, metres.
        size: (width, height) of the object, metres.
        margin: crop size as a multiple of the object's projected size.

    Returns:
        The crop (HxWx3 uint8), or None when the point is not in view.
    """
    proj = project(frame, point)
    if proj is None:
        return None
    u, v, z = proj
    fx, fy = frame.intrinsics[0], frame.intrinsics[1]
    half_w = max(24.0, margin * fx * max(size[0], 0.2) / z / 2.0)
    half_h = max(24.0, margin * fy * max(size[1], 0.15) / z / 2.0)
    x0, x1 = int(max(0, u - half_w)), int(min(frame.width, u + half_w))
    y0, y1 = int(max(0, v - half_h)), int(min(frame.height, v + half_h))
    if x1 - x0 < 8 or y1 - y0 < 8:
        return None
    return np.ascontiguousarray(frame.rgb[y0:y1, x0:x1])


def is_clear(grid: OccupancyGrid | None, x: float, y: float, radius: float = 0.4) -> bool:
    """Whether no occupied cell of the robot's own map lies within ``radius`` metres of (x, y).

    Unknown cells count as clear (the planner decides about them). A missing grid is clear.
    """
    if grid is None:
        return True
    r0, c0 = grid.world_to_cell(x, y)
    n = int(math.ceil(radius / grid.resolution))
    rows, cols = grid.shape
    ra, rb = max(0, r0 - n), min(rows, r0 + n + 1)
    ca, cb = max(0, c0 - n), min(cols, c0 + n + 1)
    if ra >= rb or ca >= cb:
        return True
    occ = grid.data[ra:rb, ca:cb] >= OccupancyGrid.OCCUPIED_THRESHOLD
    if not occ.any():
        return True
    rr, cc = np.nonzero(occ)
    cx = grid.origin[0] + (cc + ca + 0.5) * grid.resolution
    cy = grid.origin[1] + (rr + ra + 0.5) * grid.resolution
    return bool(np.min(np.hypot(cx - x, cy - y)) > radius)


def first_clear(grid: OccupancyGrid | None, poses: list[Pose2D], start: int, radius: float = 0.4) -> Pose2D:
    """The first pose from index ``start`` on (cycling) that :func:`is_clear`; ``poses[start]`` if none is."""
    n = len(poses)
    for k in range(n):
        p = poses[(start + k) % n]
        if is_clear(grid, p.x, p.y, radius):
            return p
    return poses[start % n]


def sees(grid: OccupancyGrid | None, x: float, y: float, target: tuple[float, float],
         stop_short: float = 0.3) -> bool:
    """Whether (x, y) is known free on the robot's own map with no mapped wall between it and ``target``.

    A pose in unknown space (behind a wall nobody has seen, outside the building) or one whose
    straight line to the object crosses an occupied cell is no place to look at the object from.
    The line is checked up to ``stop_short`` metres before ``target`` (the object's own wall).
    A missing grid sees everything.
    """
    if grid is None:
        return True
    r, c = grid.world_to_cell(x, y)
    if not grid.in_bounds(r, c) or not 0 <= int(grid.data[r, c]) < OccupancyGrid.FREE_THRESHOLD:
        return False
    dx, dy = target[0] - x, target[1] - y
    length = math.hypot(dx, dy) - stop_short
    if length <= 0:
        return True
    n = int(math.ceil(length / (0.5 * grid.resolution))) + 1
    t = np.linspace(0.0, length / math.hypot(dx, dy), n)
    cols = np.floor((x + t * dx - grid.origin[0]) / grid.resolution).astype(int)
    rows = np.floor((y + t * dy - grid.origin[1]) / grid.resolution).astype(int)
    rows_n, cols_n = grid.shape
    inside = (rows >= 0) & (rows < rows_n) & (cols >= 0) & (cols < cols_n)
    return not bool((grid.data[rows[inside], cols[inside]] >= OccupancyGrid.OCCUPIED_THRESHOLD).any())


def free_spot_near(
    grid: OccupancyGrid | None, x: float, y: float, clearance: float = 0.35, search: float = 2.0
) -> tuple[float, float] | None:
    """The known-free point nearest (x, y) with ``clearance`` metres to any occupied or unknown cell.

    A frontier lies on the border of unknown space, sometimes right against a wall that is not
    mapped yet; a navigation goal there can only be "reached" by planning through the unknown
    (behind the wall). This pulls such a goal back into the space the robot has seen.

    Returns:
        (x, y) within ``search`` metres, or None when no cell qualifies (or no grid is given).
    """
    if grid is None:
        return None
    from scipy import ndimage

    res = grid.resolution
    r0, c0 = grid.world_to_cell(x, y)
    n = int(math.ceil((search + clearance) / res)) + 1
    rows, cols = grid.shape
    ra, rb = max(0, r0 - n), min(rows, r0 + n + 1)
    ca, cb = max(0, c0 - n), min(cols, c0 + n + 1)
    if ra >= rb or ca >= cb:
        return None
    free = grid.free_mask()[ra:rb, ca:cb]
    if not free.any():
        return None
    room = ndimage.distance_transform_edt(free) * res
    ok = room >= clearance
    if not ok.any():
        return None
    rr, cc = np.nonzero(ok)
    px = grid.origin[0] + (cc + ca + 0.5) * res
    py = grid.origin[1] + (rr + ra + 0.5) * res
    d = np.hypot(px - x, py - y)
    k = int(np.argmin(d))
    if d[k] > search:
        return None
    return float(px[k]), float(py[k])
