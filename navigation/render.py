"""Top-down map image: North up, cardinal letters on the borders, robot, path, frontiers, trajectory.

This is the base layer of the map image the paper shows the VLM; the perception side draws the
landmark symbols on top using :func:`world_to_pixel`, which accounts for the border margin.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from PIL import Image

from reasonnav.types import OccupancyGrid, Pose2D

MARGIN = 24  # pixels of border on every side (cardinal letters)
TITLE_BAND = 20  # extra pixels above the top border, always reserved so the layout never moves

FREE_RGB = (245, 245, 240)
OCCUPIED_RGB = (25, 25, 25)
UNKNOWN_RGB = (150, 150, 150)
UNCERTAIN_RGB = (200, 200, 195)  # seen, but neither clearly free nor occupied yet
BORDER_RGB = (255, 255, 255)
PATH_RGB = (30, 100, 230)
TRAJECTORY_RGB = (240, 140, 20)
ROBOT_RGB = (220, 30, 30)
FRONTIER_RGB = (20, 170, 60)
TEXT_RGB = (0, 0, 0)


class RenderError(ValueError):
    """Bad input to the map renderer."""


def world_to_pixel(grid: OccupancyGrid, x: float, y: float, scale: int = 2) -> tuple[int, int]:
    """Map-frame metres to (u, v) pixel coordinates of an image from :func:`render_map`.

    Args:
        grid: the grid the image was rendered from.
        x: metres East.
        y: metres North.
        scale: the ``scale`` the image was rendered with (pixels per cell).

    Returns:
        (u, v): column and row in the image (v grows downwards, North is up).
    """
    rows = grid.shape[0]
    fc = (x - grid.origin[0]) / grid.resolution
    fr = (y - grid.origin[1]) / grid.resolution
    u = MARGIN + fc * scale
    v = MARGIN + TITLE_BAND + (rows - fr) * scale
    return int(math.floor(u)), int(math.floor(v))


def occupancy_rgb(grid: OccupancyGrid) -> np.ndarray:
    """One RGB pixel per cell (row 0 = south), the palette every map picture shares.

    Args:
        grid: the occupancy grid.

    Returns:
        HxWx3 uint8: unknown grey, free near-white, occupied near-black, uncertain in between.
    """
    img = np.empty(grid.data.shape + (3,), np.uint8)
    img[:] = UNKNOWN_RGB
    img[grid.free_mask()] = FREE_RGB
    occ = grid.occupied_mask()
    img[occ] = OCCUPIED_RGB
    img[(grid.data >= grid.FREE_THRESHOLD) & ~occ] = UNCERTAIN_RGB
    return img


def render_map(
    grid: OccupancyGrid,
    pose: Pose2D | None = None,
    path: Sequence[Sequence[float]] | None = None,
    frontiers: Iterable[Any] | None = None,
    trajectory: Sequence[Sequence[float]] | None = None,
    scale: int = 2,
    title: str = "",
) -> np.ndarray:
    """Draw the occupancy grid North up with overlays.

    Args:
        grid: the robot's occupancy grid.
        pose: robot pose (circle and heading arrow).
        path: planned path, (x, y) metres.
        frontiers: :class:`reasonnav.perception.frontiers.Frontier` objects (or (x, y) points);
            drawn as markers at their midpoints.
        trajectory: driven trajectory, (x, y) metres.
        scale: pixels per grid cell (integer >= 1).
        title: text above the map.

    Returns:
        HxWx3 uint8 RGB image of size
        ``(rows * scale + 2 * MARGIN + TITLE_BAND, cols * scale + 2 * MARGIN)``.

    Raises:
        RenderError: on a bad grid or scale.
    """
    if not isinstance(grid, OccupancyGrid) or grid.data.ndim != 2:
        raise RenderError("render_map needs an OccupancyGrid with 2D data")
    if not isinstance(scale, int) or scale < 1:
        raise RenderError(f"scale must be an integer >= 1, got {scale!r}")
    rows, cols = grid.shape
    base = np.repeat(np.repeat(occupancy_rgb(grid)[::-1], scale, axis=0), scale, axis=1)  # row 0 is south: flip

    height = rows * scale + 2 * MARGIN + TITLE_BAND
    width = cols * scale + 2 * MARGIN
    img = np.empty((height, width, 3), dtype=np.uint8)
    img[:] = BORDER_RGB
    top = MARGIN + TITLE_BAND
    img[top : top + rows * scale, MARGIN : MARGIN + cols * scale] = base
    cv2.rectangle(img, (MARGIN - 1, top - 1), (MARGIN + cols * scale, top + rows * scale), (0, 0, 0), 1)

    def px(p: Sequence[float]) -> tuple[int, int]:
        return world_to_pixel(grid, float(p[0]), float(p[1]), scale)

    thick = max(1, scale // 2)
    if trajectory is not None and len(trajectory) > 1:
        pts = np.array([px(p) for p in trajectory], dtype=np.int32)
        cv2.polylines(img, [pts], False, TRAJECTORY_RGB, thick, cv2.LINE_AA)
    if path is not None and len(path) > 1:
        pts = np.array([px(p) for p in path], dtype=np.int32)
        cv2.polylines(img, [pts], False, PATH_RGB, thick, cv2.LINE_AA)
    if frontiers is not None:
        marker = max(8, 3 * scale)
        for f in frontiers:
            mid = getattr(f, "midpoint", f)
            cv2.drawMarker(img, px(mid), FRONTIER_RGB, cv2.MARKER_STAR, marker, max(1, scale // 2 + 1))
    if pose is not None:
        u, v = px((pose.x, pose.y))
        radius = max(4, int(round(0.3 / grid.resolution * scale)))
        cv2.circle(img, (u, v), radius, ROBOT_RGB, -1, cv2.LINE_AA)
        tip = (int(round(u + 2.2 * radius * math.cos(pose.yaw))), int(round(v - 2.2 * radius * math.sin(pose.yaw))))
        cv2.arrowedLine(img, (u, v), tip, ROBOT_RGB, max(2, scale), cv2.LINE_AA, tipLength=0.4)

    font = cv2.FONT_HERSHEY_SIMPLEX
    mid_u = MARGIN + cols * scale // 2
    mid_v = top + rows * scale // 2
    _put_centered(img, "N", (mid_u, top - MARGIN // 2), font)
    _put_centered(img, "S", (mid_u, top + rows * scale + MARGIN // 2), font)
    _put_centered(img, "W", (MARGIN // 2, mid_v), font)
    _put_centered(img, "E", (MARGIN + cols * scale + MARGIN // 2, mid_v), font)
    if title:
        cv2.putText(img, title, (MARGIN, TITLE_BAND - 4), font, 0.5, TEXT_RGB, 1, cv2.LINE_AA)
    return img


def save_png(image: np.ndarray, path: str | Path) -> None:
    """Write an RGB uint8 image as PNG.

    Raises:
        RenderError: when the array is not HxWx3 uint8.
    """
    if not isinstance(image, np.ndarray) or image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
        raise RenderError("save_png needs an HxWx3 uint8 RGB image")
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.ascontiguousarray(image)).save(p, format="PNG")


def _put_centered(img: np.ndarray, text: str, center: tuple[int, int], font: int) -> None:
    (tw, th), _ = cv2.getTextSize(text, font, 0.55, 2)
    org = (int(center[0] - tw / 2), int(center[1] + th / 2))
    cv2.putText(img, text, org, font, 0.55, TEXT_RGB, 2, cv2.LINE_AA)
