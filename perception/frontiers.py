"""Frontier extraction, following VLFM (Yokoyama et al., ICRA 2024) and ReasonNav's appendix.

Obstacles are dilated by the robot radius; the explored free region that contains the robot is
kept; its contour (OpenCV ``findContours``) is split into contiguous segments that border unknown
space (not obstacles); each segment's waypoint is the point halfway along it by accumulated arc
length. Segments shorter than ``min_size`` (tiny unexplored pockets, specks) are dropped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from reasonnav.types import OccupancyGrid


class FrontierError(ValueError):
    """Bad input to frontier extraction."""


@dataclass
class Frontier:
    """A boundary segment between the explored region and unknown space.

    Attributes:
        midpoint: (x, y) map-frame metres of the point halfway along the segment (inside the
            explored, robot-reachable region).
        size: metres of boundary.
        points: Nx2 float array of the segment's (x, y) points in metres, in contour order.
    """

    midpoint: tuple[float, float]
    size: float
    points: np.ndarray = field(repr=False)


def extract_frontiers(
    grid: OccupancyGrid,
    robot_xy: tuple[float, float],
    robot_radius: float = 0.3,
    min_size: float = 0.5,
) -> list[Frontier]:
    """Find the frontiers of the region the robot can reach.

    Args:
        grid: the robot's occupancy grid.
        robot_xy: robot position (x, y), metres.
        robot_radius: metres; obstacles are dilated by this much.
        min_size: metres; shorter boundary segments are dropped.

    Returns:
        Frontiers, largest first. Empty when the robot is not in (or next to) explored free space.

    Raises:
        FrontierError: on a malformed grid or negative sizes.
    """
    if not isinstance(grid, OccupancyGrid) or grid.data.ndim != 2:
        raise FrontierError("extract_frontiers needs an OccupancyGrid with 2D data")
    if robot_radius < 0 or min_size < 0:
        raise FrontierError(f"robot_radius and min_size must be >= 0, got {robot_radius}, {min_size}")
    res = grid.resolution
    # One cell of unknown padding: explored space reaching the grid edge borders the unknown.
    data = np.pad(grid.data, 1, constant_values=-1)
    free = ((data >= 0) & (data < OccupancyGrid.FREE_THRESHOLD)).astype(np.uint8)
    occ = (data >= OccupancyGrid.OCCUPIED_THRESHOLD).astype(np.uint8)
    # Cells neither free nor occupied (never seen, or still uncertain) count as unexplored.
    unknown = ((free == 0) & (occ == 0)).astype(np.uint8)

    rad = int(math.ceil(robot_radius / res))
    if rad > 0:
        disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * rad + 1, 2 * rad + 1))
        occ_dil = cv2.dilate(occ, disk)
    else:
        occ_dil = occ
    navigable = free & (1 - occ_dil)

    seed = _seed_cell(navigable, grid, robot_xy, rad + 2)
    if seed is None:
        return []
    h, w = navigable.shape
    ff_mask = np.zeros((h + 2, w + 2), dtype=np.uint8)
    cv2.floodFill(navigable, ff_mask, (seed[1], seed[0]), 2, flags=8)
    region = (navigable == 2).astype(np.uint8)

    # A contour pixel is on a frontier if it touches unknown space that is not dilated obstacle.
    open_unknown = unknown & (1 - occ_dil)
    touches = cv2.dilate(open_unknown, np.ones((3, 3), np.uint8)).astype(bool)

    contours, _ = cv2.findContours(region, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    frontiers: list[Frontier] = []
    for contour in contours:
        pts = contour.reshape(-1, 2)  # (col, row) in the padded grid
        if len(pts) < 2:
            continue
        flags = touches[pts[:, 1], pts[:, 0]]
        for seg in _runs(pts, flags):
            xy = np.column_stack(
                (
                    grid.origin[0] + (seg[:, 0] - 1 + 0.5) * res,
                    grid.origin[1] + (seg[:, 1] - 1 + 0.5) * res,
                )
            )
            steps = np.hypot(*np.diff(xy, axis=0).T) if len(xy) > 1 else np.zeros(0)
            size = float(steps.sum()) + res  # a lone cell still spans one cell of boundary
            if size < min_size:
                continue
            frontiers.append(Frontier(midpoint=_arc_midpoint(xy, steps), size=size, points=xy))
    frontiers.sort(key=lambda f: -f.size)
    return frontiers


def _seed_cell(
    navigable: np.ndarray, grid: OccupancyGrid, robot_xy: tuple[float, float], radius: int
) -> tuple[int, int] | None:
    """The robot's cell in the padded grid, or the nearest navigable cell within ``radius``."""
    r, c = grid.world_to_cell(float(robot_xy[0]), float(robot_xy[1]))
    r, c = r + 1, c + 1
    h, w = navigable.shape
    if 0 <= r < h and 0 <= c < w and navigable[r, c]:
        return r, c
    r0, r1 = max(0, r - radius), min(h, r + radius + 1)
    c0, c1 = max(0, c - radius), min(w, c + radius + 1)
    if r1 <= r0 or c1 <= c0:
        return None
    rr, cc = np.nonzero(navigable[r0:r1, c0:c1])
    if rr.size == 0:
        return None
    k = int(np.argmin((rr + r0 - r) ** 2 + (cc + c0 - c) ** 2))
    return int(rr[k] + r0), int(cc[k] + c0)


def _runs(pts: np.ndarray, flags: np.ndarray) -> list[np.ndarray]:
    """Split a closed contour into maximal runs of flagged points (wrapping around the end)."""
    if flags.all():
        return [pts]
    if not flags.any():
        return []
    # Rotate so the contour starts just after an unflagged point: no run wraps around the end.
    first_off = int(np.argmin(flags))
    pts = np.roll(pts, -first_off - 1, axis=0)
    flags = np.roll(flags, -first_off - 1)
    edges = np.diff(np.concatenate(([0], flags.astype(np.int8), [0])))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)
    return [pts[s:e] for s, e in zip(starts, ends, strict=True)]


def _arc_midpoint(xy: np.ndarray, steps: np.ndarray) -> tuple[float, float]:
    """Point halfway along a polyline by accumulated distance."""
    if len(xy) == 1 or steps.sum() == 0:
        return float(xy[0, 0]), float(xy[0, 1])
    cum = np.concatenate(([0.0], np.cumsum(steps)))
    half = cum[-1] / 2.0
    i = int(np.searchsorted(cum, half, side="right")) - 1
    i = min(max(i, 0), len(steps) - 1)
    frac = (half - cum[i]) / steps[i] if steps[i] > 0 else 0.0
    p = xy[i] + frac * (xy[i + 1] - xy[i])
    return float(p[0]), float(p[1])
