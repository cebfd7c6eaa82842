"""The top-down landmark map shown to the VLM (paper Sec. 3.1 "VLM Input and Output").

"The map is colored based on occupancy and explored areas, and for each landmark, we plot its
location on the map with a symbol of its category and its index number." Two views:

* :func:`render_decision_map`: North up, borders labelled N / S / E / W (decision prompt).
* :func:`render_facing_map`: rotated so up is the robot's facing; the note prompt says "The image is
  already aligned with relative directions, so left means left on the image". A compass arrow
  shows North and each border names the cardinal direction it faces.

Images are HxWx3 uint8 RGB. Index numbers are the positions in ``snapshot.landmarks``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from reasonnav.navigation.render import UNKNOWN_RGB, occupancy_rgb
from reasonnav.perception.landmarks import (
    DOOR,
    ELEVATOR,
    FRONTIER,
    PERSON,
    SIGN,
    Landmark,
    Snapshot,
    yaw_to_cardinal,
)
from reasonnav.types import OccupancyGrid

TRAJECTORY_RGB = (230, 40, 40)
ROBOT_RGB = (220, 0, 0)
VISITED_RGB = (120, 120, 120)

#: Category -> (symbol, RGB colour) used on the map and in its legend.
SYMBOLS: dict[str, tuple[str, tuple[int, int, int]]] = {
    DOOR: ("square", (150, 75, 0)),
    SIGN: ("diamond", (0, 90, 220)),
    PERSON: ("circle", (0, 160, 60)),
    FRONTIER: ("star", (255, 140, 0)),
    ELEVATOR: ("triangle", (150, 0, 170)),
}
DEFAULT_SYMBOL = ("cross", (200, 0, 120))

#: How the prompts describe each symbol (the paper inlines icon images; we describe what is drawn).
SYMBOL_DESCRIPTIONS: dict[str, str] = {
    "robot": "red arrow",
    "door": "brown square",
    "sign": "blue diamond",
    "person": "green circle",
    "frontier": "orange star",
    "elevator": "purple triangle",
}


class MapImageError(ValueError):
    """A map that cannot be drawn (empty grid, bad size)."""


class _View:
    """World (x, y) metres -> image (u, v) pixels: rotation so ``up_yaw`` points up, scale, offset."""

    def __init__(self, up_yaw: float, points: np.ndarray, size: int, margin: int) -> None:
        a = math.pi / 2 - up_yaw  # rotate the world by a: up_yaw -> North
        self.rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
        r = points @ self.rot.T
        lo, hi = r.min(axis=0), r.max(axis=0)
        span = np.maximum(hi - lo, 1.0)
        avail = size - 2 * margin
        self.scale = float(avail / span.max())
        centre = (lo + hi) / 2
        self.cx, self.cy = float(centre[0]), float(centre[1])
        self.size = size

    def to_px(self, xy: np.ndarray) -> np.ndarray:
        r = np.atleast_2d(xy) @ self.rot.T
        u = (r[:, 0] - self.cx) * self.scale + self.size / 2
        v = self.size / 2 - (r[:, 1] - self.cy) * self.scale
        return np.stack([u, v], axis=1)

    def affine(self) -> np.ndarray:
        """2x3 matrix mapping world (x, y) to pixels."""
        s = self.scale
        flip = np.array([[s, 0.0], [0.0, -s]])
        m = flip @ self.rot
        t = np.array([self.size / 2 - s * self.cx, self.size / 2 + s * self.cy])
        return np.hstack([m, t[:, None]])




def _extent_points(grid: OccupancyGrid, snapshot: Snapshot, trajectory: Sequence[Sequence[float]] | None) -> np.ndarray:
    pts = [[snapshot.robot.x, snapshot.robot.y]]
    known = np.argwhere(grid.data >= 0)
    if len(known):
        (r0, c0), (r1, c1) = known.min(axis=0), known.max(axis=0)
        ox, oy = grid.origin
        res = grid.resolution
        pts += [[ox + c0 * res, oy + r0 * res], [ox + (c1 + 1) * res, oy + (r1 + 1) * res],
                [ox + c0 * res, oy + (r1 + 1) * res], [ox + (c1 + 1) * res, oy + r0 * res]]
    pts += [list(lm.xy) for lm in snapshot.landmarks]
    if trajectory:
        pts += [[float(p[0]), float(p[1])] for p in trajectory]
    p = np.asarray(pts, dtype=float)
    # A little room around everything (metres).
    lo, hi = p.min(axis=0) - 1.5, p.max(axis=0) + 1.5
    return np.array([[lo[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]], [hi[0], lo[1]]])


def _text(img: np.ndarray, text: str, org: tuple[int, int], scale: float, colour: tuple[int, int, int],
          thickness: int = 1, centred: bool = False, outline: bool = True) -> None:
    (tw, th), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, thickness)
    x, y = org
    if centred:
        x, y = x - tw // 2, y + th // 2
    if outline:
        cv2.putText(img, text, (x, y), cv2.FONT_HERSHEY_SIMPLEX, scale, (255, 255, 255), thickness + 3, cv2.LINE_AA)
    cv2.putText(img, text, (x, y), cv2.FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv2.LINE_AA)


def _symbol(img: np.ndarray, kind: str, c: tuple[int, int], r: int, colour: tuple[int, int, int], filled: bool) -> None:
    x, y = c
    th = -1 if filled else 2
    if kind == "square":
        cv2.rectangle(img, (x - r, y - r), (x + r, y + r), colour, th, cv2.LINE_AA)
    elif kind == "circle":
        cv2.circle(img, (x, y), r, colour, th, cv2.LINE_AA)
    elif kind == "diamond":
        pts = np.array([[x, y - r - 2], [x + r + 2, y], [x, y + r + 2], [x - r - 2, y]], np.int32)
        cv2.fillPoly(img, [pts], colour, cv2.LINE_AA) if filled else cv2.polylines(img, [pts], True, colour, 2)
    elif kind == "triangle":
        pts = np.array([[x, y - r - 2], [x + r + 2, y + r], [x - r - 2, y + r]], np.int32)
        cv2.fillPoly(img, [pts], colour, cv2.LINE_AA) if filled else cv2.polylines(img, [pts], True, colour, 2)
    elif kind == "star":
        pts = []
        for k in range(10):
            a = -math.pi / 2 + k * math.pi / 5
            rr = (r + 3) if k % 2 == 0 else (r + 3) * 0.45
            pts.append([x + rr * math.cos(a), y + rr * math.sin(a)])
        arr = np.array(pts, np.int32)
        cv2.fillPoly(img, [arr], colour, cv2.LINE_AA) if filled else cv2.polylines(img, [arr], True, colour, 2)
    else:
        cv2.line(img, (x - r, y - r), (x + r, y + r), colour, 3, cv2.LINE_AA)
        cv2.line(img, (x - r, y + r), (x + r, y - r), colour, 3, cv2.LINE_AA)
    if filled:
        # Dark outline keeps symbols readable on any background.
        if kind == "circle":
            cv2.circle(img, (x, y), r, (0, 0, 0), 1, cv2.LINE_AA)
        elif kind == "square":
            cv2.rectangle(img, (x - r, y - r), (x + r, y + r), (0, 0, 0), 1, cv2.LINE_AA)


def _landmark(img: np.ndarray, view: _View, lm: Landmark, index: int, r: int, font: float) -> None:
    kind, colour = SYMBOLS.get(lm.category, DEFAULT_SYMBOL)
    u, v = view.to_px(np.array(lm.xy))[0]
    c = (int(round(u)), int(round(v)))
    _symbol(img, kind, c, r, VISITED_RGB if lm.visited else colour, filled=not lm.visited)
    _text(img, str(index), (c[0] + r + 2, c[1] - r - 2), font, (0, 0, 0), 2)


def _robot(img: np.ndarray, view: _View, x: float, y: float, yaw: float, r: int) -> None:
    u, v = view.to_px(np.array([x, y]))[0]
    tip = view.to_px(np.array([x + math.cos(yaw), y + math.sin(yaw)]))[0]
    d = tip - np.array([u, v])
    d /= max(np.linalg.norm(d), 1e-9)
    n = np.array([-d[1], d[0]])
    c = np.array([u, v])
    pts = np.array([c + d * 2.2 * r, c - d * r + n * r * 1.1, c - d * 0.4 * r, c - d * r - n * r * 1.1], np.int32)
    cv2.fillPoly(img, [pts], ROBOT_RGB, cv2.LINE_AA)
    cv2.polylines(img, [pts], True, (0, 0, 0), 1, cv2.LINE_AA)


def _render(grid: OccupancyGrid, snapshot: Snapshot, size: int, trajectory: Sequence[Sequence[float]] | None,
            up_yaw: float, border_labels: tuple[str, str, str, str], compass: bool) -> np.ndarray:
    if size < 128:
        raise MapImageError(f"map image size must be at least 128 px, got {size}")
    if grid.data.ndim != 2 or grid.data.size == 0:
        raise MapImageError(f"occupancy grid must be a non-empty 2D array, got shape {grid.data.shape}")
    margin = max(28, size // 24)
    view = _View(up_yaw, _extent_points(grid, snapshot, trajectory), size, margin)
    # Base layer: warp the grid (cell (col, row) -> world -> pixel) with nearest-neighbour lookup.
    res = grid.resolution
    ox, oy = grid.origin
    cell_to_world = np.array([[res, 0.0, ox + 0.5 * res], [0.0, res, oy + 0.5 * res], [0.0, 0.0, 1.0]])
    m = view.affine() @ cell_to_world
    img = cv2.warpAffine(occupancy_rgb(grid), m, (size, size), flags=cv2.INTER_NEAREST,
                         borderMode=cv2.BORDER_CONSTANT, borderValue=UNKNOWN_RGB)
    font = size / 1400.0
    if trajectory is not None and len(trajectory) >= 2:
        px = view.to_px(np.asarray([[p[0], p[1]] for p in trajectory], float)).astype(np.int32)
        cv2.polylines(img, [px], False, TRAJECTORY_RGB, max(2, size // 300), cv2.LINE_AA)
    r = max(5, size // 90)
    for i, lm in enumerate(snapshot.landmarks):
        _landmark(img, view, lm, i, r, font * 1.1)
    rb = snapshot.robot
    _robot(img, view, rb.x, rb.y, rb.yaw, r + 2)
    # Border labels: top, bottom, right, left.
    top, bottom, right, left = border_labels
    fs = font * 1.3
    _text(img, top, (size // 2, margin // 2), fs, (0, 0, 0), 2, centred=True)
    _text(img, bottom, (size // 2, size - margin // 2), fs, (0, 0, 0), 2, centred=True)
    (tw, _), _ = cv2.getTextSize(right, cv2.FONT_HERSHEY_SIMPLEX, fs, 2)
    _text(img, right, (size - tw - 4, size // 2), fs, (0, 0, 0), 2)
    _text(img, left, (4, size // 2), fs, (0, 0, 0), 2)
    if compass:
        c = np.array([size - margin * 2.2, margin * 2.2])
        nvec = view.to_px(np.array([0.0, 1.0]))[0] - view.to_px(np.array([0.0, 0.0]))[0]
        nvec /= max(np.linalg.norm(nvec), 1e-9)
        tip = (c + nvec * margin * 1.4).astype(int)
        cv2.arrowedLine(img, tuple(c.astype(int)), tuple(tip), (0, 0, 0), 2, cv2.LINE_AA, tipLength=0.35)
        _text(img, "N", tuple((c + nvec * margin * 1.9).astype(int)), fs, (0, 0, 0), 2, centred=True)
    _legend(img, snapshot, size, font)
    return img


def _legend(img: np.ndarray, snapshot: Snapshot, size: int, font: float) -> None:
    cats = [c for c in SYMBOLS if any(lm.category == c for lm in snapshot.landmarks)]
    x, y = 6, size - 8 - 18 * len(cats)
    for c in cats:
        kind, colour = SYMBOLS[c]
        _symbol(img, kind, (x + 8, y), 6, colour, True)
        _text(img, c, (x + 20, y + 5), font, (0, 0, 0), 1)
        y += 18


def render_decision_map(grid: OccupancyGrid, snapshot: Snapshot, size: int = 768,
                        trajectory: Sequence[Sequence[float]] | None = None) -> np.ndarray:
    """The decision prompt's map: North up, borders N/S/E/W, landmarks with index numbers, robot.

    Args:
        grid: the robot's occupancy map.
        snapshot: the landmarks in index order and the robot pose.
        size: image side, pixels.
        trajectory: (x, y) points the robot drove through, metres.

    Returns:
        size x size x 3 uint8 RGB image.
    """
    return _render(grid, snapshot, size, trajectory, math.pi / 2, ("N", "S", "E", "W"), compass=False)


def render_facing_map(grid: OccupancyGrid, snapshot: Snapshot, size: int = 768,
                      trajectory: Sequence[Sequence[float]] | None = None) -> np.ndarray:
    """The note prompt's map: rotated so up is the robot's facing (left on the image = robot's left).

    Borders name the cardinal direction each faces (e.g. top "North-East" when the robot faces
    North-East) and a compass arrow shows North.
    """
    yaw = snapshot.robot.yaw
    labels = (
        yaw_to_cardinal(yaw),
        yaw_to_cardinal(yaw + math.pi),
        yaw_to_cardinal(yaw - math.pi / 2),
        yaw_to_cardinal(yaw + math.pi / 2),
    )
    return _render(grid, snapshot, size, trajectory, yaw, labels, compass=True)


def world_to_image(grid: OccupancyGrid, snapshot: Snapshot, xy: tuple[float, float], size: int = 768,
                   trajectory: Sequence[Sequence[float]] | None = None, facing: bool = False) -> tuple[float, float]:
    """Pixel (u, v) where :func:`render_decision_map` (or the facing map) draws map point ``xy``."""
    up = snapshot.robot.yaw if facing else math.pi / 2
    view = _View(up, _extent_points(grid, snapshot, trajectory), size, max(28, size // 24))
    u, v = view.to_px(np.array(xy, float))[0]
    return float(u), float(v)


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write an RGB uint8 image as PNG; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_RGB2BGR)):
        raise MapImageError(f"could not write PNG to {path}")
    return path
