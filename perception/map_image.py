"""The top-down landmark map shown to the VLM (paper Sec. 3.1 "VLM Input and Output").

"The map is colored based on occupancy and explored areas, and for each landmark, we plot its
location on the map with a symbol of its category and its index number." Two views:

* :func:`render_decision_map`: North up, borders labelled N / S / E / W (decision prompt).
* :func:`render_facing_map`: rotated so up is the robot's facing; the note prompt says "The image is
  already aligned with relative directions, so left means left on the image". A compass arrow
  shows North and each border names the cardinal direction it faces.

Images are HxWx3 uint8 RGB. Index numbers are the positions in ``snapshot.landmarks``, drawn as
black digits on white boxes placed so that no box covers another box or any symbol (crowded
symbols are labelled first; a box moved away from its symbol gets a leader line); the legend names
the categories present and "visited (any kind)" (hollow grey). :func:`index_legibility` measures
the share of drawn indices the project's OCR recovers from the picture.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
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
    # The known cells' bounding box from per-row and per-column flags (argwhere over a whole map made
    # two int64 indices per known cell: ~20 MB and ~50 ms on the hospital's map, per call).
    known = grid.data >= 0
    rows, cols = np.flatnonzero(known.any(axis=1)), np.flatnonzero(known.any(axis=0))
    if len(rows):
        r0, r1, c0, c1 = int(rows[0]), int(rows[-1]), int(cols[0]), int(cols[-1])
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


def _landmark(img: np.ndarray, view: _View, lm: Landmark, r: int) -> tuple[int, int]:
    kind, colour = SYMBOLS.get(lm.category, DEFAULT_SYMBOL)
    u, v = view.to_px(np.array(lm.xy))[0]
    c = (int(round(u)), int(round(v)))
    _symbol(img, kind, c, r, VISITED_RGB if lm.visited else colour, filled=not lm.visited)
    return c


#: Index labels: black digits on a white box (what the project's OCR and a VLM read best).
LABEL_FONT = cv2.FONT_HERSHEY_SIMPLEX
LABEL_PAD = 2
#: Leader lines: a colour no symbol uses, visible on walls (black) and free space (white) alike.
LEADER_RGB = (230, 0, 160)


@dataclass
class IndexLabel:
    """Where an index number was drawn: its text box (pixels, x0 y0 x1 y1) and the symbol it names."""

    index: int
    box: tuple[int, int, int, int]
    anchor: tuple[int, int]
    leader: bool


def _candidates(anchor: tuple[int, int], w: int, h: int, r: int) -> list[tuple[int, int]]:
    """Top-left corners to try for a w x h label, nearest first: the 8 spots around the symbol, then rings."""
    x, y = anchor
    g = r + 6  # gap between symbol centre and box (clear of the symbol's own reserved square)
    near = [(x + g, y - g - h), (x + g, y - h // 2), (x + g, y + g), (x - w // 2, y + g),
            (x - g - w, y + g), (x - g - w, y - h // 2), (x - g - w, y - g - h), (x - w // 2, y - g - h)]
    rings = []
    for d in (r + 16, r + 30, r + 46, r + 64, r + 86, r + 110, r + 140, r + 175, r + 215, r + 260):
        for k in range(24):
            a = -math.pi / 4 + k * math.pi / 12
            cx, cy = x + d * math.cos(a), y - d * math.sin(a)
            rings.append((int(round(cx - w / 2)), int(round(cy - h / 2))))
    return near + rings


def place_index_labels(size: int, anchors: Sequence[tuple[int, int]], r: int, font: float, thickness: int,
                       blocked: np.ndarray) -> list[IndexLabel]:
    """Place index labels without overlap (greedy, crowded symbols first; leader lines when moved away).

    Args:
        size: image side, pixels.
        anchors: symbol centres in index order, pixels.
        r: symbol radius, pixels.
        font: cv2 font scale.
        thickness: stroke thickness.
        blocked: size x size bool mask of pixels a label must not cover (symbols, legend, borders);
            updated with the placed boxes and leader lines.

    Returns:
        One :class:`IndexLabel` per anchor, in index order.
    """
    pts = np.asarray(anchors, float).reshape(-1, 2)
    crowd = [int(((np.hypot(*(pts - p).T)) < 60).sum()) for p in pts]
    order = sorted(range(len(anchors)), key=lambda i: -crowd[i])
    out: dict[int, IndexLabel] = {}
    for i in order:
        (tw, th), base = cv2.getTextSize(str(i), LABEL_FONT, font, thickness)
        w, h = tw + 2 * LABEL_PAD, th + base + 2 * LABEL_PAD
        best, best_cost = None, None
        for k, (x0, y0) in enumerate(_candidates(anchors[i], w, h, r)):
            x1, y1 = x0 + w, y0 + h
            if x0 < 1 or y0 < 1 or x1 > size - 1 or y1 > size - 1:
                continue
            cost = int(blocked[max(0, y0 - 1) : y1 + 1, max(0, x0 - 1) : x1 + 1].sum())
            if cost == 0:
                best = (x0, y0, x1, y1, k >= 8)
                break
            if best_cost is None or cost < best_cost:
                best, best_cost = (x0, y0, x1, y1, k >= 8), cost
        if best is None:  # a symbol at the very edge: keep the label inside the picture
            x0 = min(max(anchors[i][0] + r + 2, 1), size - w - 1)
            y0 = min(max(anchors[i][1] - r - h, 1), size - h - 1)
            best = (x0, y0, x0 + w, y0 + h, False)
        x0, y0, x1, y1, leader = best
        blocked[y0:y1, x0:x1] = True
        if leader:
            end = _nearest_on_box(anchors[i], (x0, y0, x1, y1))
            line = np.zeros(blocked.shape, np.uint8)
            cv2.line(line, anchors[i], end, 1, 1)
            blocked |= line.astype(bool)
        out[i] = IndexLabel(i, (x0, y0, x1, y1), anchors[i], leader)
    return [out[i] for i in range(len(anchors))]


def _nearest_on_box(p: tuple[int, int], box: tuple[int, int, int, int]) -> tuple[int, int]:
    x0, y0, x1, y1 = box
    return (int(min(max(p[0], x0), x1 - 1)), int(min(max(p[1], y0), y1 - 1)))


def _draw_label(img: np.ndarray, lab: IndexLabel, font: float, thickness: int, r: int) -> None:
    x0, y0, x1, y1 = lab.box
    if lab.leader:
        end = _nearest_on_box(lab.anchor, lab.box)
        d = np.subtract(end, lab.anchor).astype(float)
        n = max(float(np.hypot(*d)), 1e-6)
        start = (int(round(lab.anchor[0] + d[0] / n * (r + 1))), int(round(lab.anchor[1] + d[1] / n * (r + 1))))
        cv2.line(img, start, end, LEADER_RGB, 2, cv2.LINE_AA)
    cv2.rectangle(img, (x0, y0), (x1 - 1, y1 - 1), (255, 255, 255), -1)
    cv2.rectangle(img, (x0, y0), (x1 - 1, y1 - 1), (110, 110, 110), 1)
    (tw, th), base = cv2.getTextSize(str(lab.index), LABEL_FONT, font, thickness)
    cv2.putText(img, str(lab.index), (x0 + LABEL_PAD, y0 + LABEL_PAD + th), LABEL_FONT, font, (0, 0, 0), thickness,
                cv2.LINE_AA)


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
    return _render_labelled(grid, snapshot, size, trajectory, up_yaw, border_labels, compass)[0]


def _render_labelled(grid: OccupancyGrid, snapshot: Snapshot, size: int,
                     trajectory: Sequence[Sequence[float]] | None, up_yaw: float,
                     border_labels: tuple[str, str, str, str], compass: bool) -> tuple[np.ndarray, list[IndexLabel]]:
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
    anchors = [_landmark(img, view, lm, r) for lm in snapshot.landmarks]
    rb = snapshot.robot
    _robot(img, view, rb.x, rb.y, rb.yaw, r + 2)
    # What labels must not cover: every symbol, the robot, the border letters and the legend.
    blocked = np.zeros((size, size), bool)
    for (x, y) in anchors:
        blocked[max(0, y - r - 3) : y + r + 4, max(0, x - r - 3) : x + r + 4] = True
    ru, rv = (int(round(c)) for c in view.to_px(np.array([rb.x, rb.y]))[0])
    blocked[max(0, rv - 3 * r) : rv + 3 * r, max(0, ru - 3 * r) : ru + 3 * r] = True
    blocked[:margin, size // 2 - margin : size // 2 + margin] = True
    blocked[size - margin :, size // 2 - margin : size // 2 + margin] = True
    blocked[size // 2 - margin : size // 2 + margin, :margin] = True
    blocked[size // 2 - margin : size // 2 + margin, size - margin :] = True
    lx0, ly0, lx1, ly1 = _legend_box(snapshot, size, font)
    blocked[ly0:ly1, lx0:lx1] = True
    if compass:
        blocked[: int(margin * 4.4), size - int(margin * 4.4) :] = True
    # Digits about 18 px tall at 768 px: the size the project's OCR reads back reliably (docs/vlm.md).
    label_font = max(0.4, size / 900.0)
    stroke = 1 if size < 512 else 2
    labels = place_index_labels(size, anchors, r, label_font, stroke, blocked)
    for lab in labels:
        _draw_label(img, lab, label_font, stroke, r)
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
    return img, labels


def _legend_rows(snapshot: Snapshot) -> list[tuple[str, str, tuple[int, int, int], bool]]:
    """(text, symbol kind, colour, filled) per legend row: the categories present, then visited."""
    present = {lm.category for lm in snapshot.landmarks}
    rows = [(c, SYMBOLS[c][0], SYMBOLS[c][1], True) for c in SYMBOLS if c in present]
    if any(lm.visited for lm in snapshot.landmarks):
        rows.append(("visited (any kind)", "square", VISITED_RGB, False))
    return rows


def _legend_box(snapshot: Snapshot, size: int, font: float) -> tuple[int, int, int, int]:
    rows = _legend_rows(snapshot)
    width = max([cv2.getTextSize(t, cv2.FONT_HERSHEY_SIMPLEX, font, 1)[0][0] for t, *_ in rows] or [0]) + 26
    return 2, size - 12 - 18 * len(rows), 8 + width, size - 2


def _legend(img: np.ndarray, snapshot: Snapshot, size: int, font: float) -> None:
    rows = _legend_rows(snapshot)
    x0, y0, x1, y1 = _legend_box(snapshot, size, font)
    if rows:
        cv2.rectangle(img, (x0, y0), (x1, y1), (255, 255, 255), -1)
        cv2.rectangle(img, (x0, y0), (x1, y1), (110, 110, 110), 1)
    x, y = 6, y0 + 12
    for text, kind, colour, filled in rows:
        _symbol(img, kind, (x + 8, y), 6, colour, filled)
        _text(img, text, (x + 20, y + 5), font, (0, 0, 0), 1, outline=False)
        y += 18


def decision_map_labels(grid: OccupancyGrid, snapshot: Snapshot, size: int = 768,
                        trajectory: Sequence[Sequence[float]] | None = None) -> tuple[np.ndarray, list[IndexLabel]]:
    """:func:`render_decision_map` and where each index number was drawn (for legibility checks)."""
    return _render_labelled(grid, snapshot, size, trajectory, math.pi / 2, ("N", "S", "E", "W"), compass=False)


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
    return image_mapper(grid, snapshot, size=size, trajectory=trajectory, facing=facing)(xy)


def image_mapper(grid: OccupancyGrid, snapshot: Snapshot, size: int = 768,
                 trajectory: Sequence[Sequence[float]] | None = None,
                 facing: bool = False) -> Callable[[tuple[float, float]], tuple[float, float]]:
    """:func:`world_to_image` for many points: the picture's view is worked out once."""
    up = snapshot.robot.yaw if facing else math.pi / 2
    view = _View(up, _extent_points(grid, snapshot, trajectory), size, max(28, size // 24))

    def to_px(xy: tuple[float, float]) -> tuple[float, float]:
        u, v = view.to_px(np.array(xy, float))[0]
        return float(u), float(v)

    return to_px


def index_legibility(image: np.ndarray, labels: Sequence[IndexLabel], min_score: float = 0.3) -> tuple[int, int]:
    """(recovered, drawn): how many index labels the project's OCR reads back from the picture.

    A label counts as recovered when :func:`reasonnav.vlm.ocr.read_text` finds its number as a
    token whose box centre lies inside the label's box (grown by 4 px).
    """
    import re

    from reasonnav.vlm import ocr

    found: list[tuple[str, float, float]] = []
    for text, _, box in ocr.read_text(image, min_score=min_score):
        cx, cy = box.mean(axis=0)
        found += [(m.group(), float(cx), float(cy)) for m in re.finditer(r"\d+", text)]
    ok = 0
    for lab in labels:
        x0, y0, x1, y1 = lab.box
        ok += any(t == str(lab.index) and x0 - 4 <= cx <= x1 + 4 and y0 - 4 <= cy <= y1 + 4 for t, cx, cy in found)
    return ok, len(labels)


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write an RGB uint8 image as PNG; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_RGB2BGR)):
        raise MapImageError(f"could not write PNG to {path}")
    return path
