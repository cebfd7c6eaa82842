"""Frontier extraction, following VLFM (Yokoyama et al., ICRA 2024) and ReasonNav's appendix.

Obstacles are dilated by the robot radius; the explored free region that contains the robot is
kept; its contour (OpenCV ``findContours``) is split into contiguous segments that border unknown
space (not obstacles); each segment's waypoint is the point halfway along it by accumulated arc
length. Segments shorter than ``min_size`` (tiny unexplored pockets, specks) are dropped.
"""

from __future__ import annotations

import math
import threading
import weakref
from dataclasses import dataclass, field

import cv2
import numpy as np

from reasonnav.navigation.mapping import MapGrid, MapHistory, expand_box, merge_boxes, replay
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
    history = grid.history if isinstance(grid, MapGrid) else None
    if history is not None:
        return _extract_incremental(grid, history, robot_xy, robot_radius, min_size)
    data = np.pad(grid.data, 1, constant_values=-1)
    navigable, touches = _masks(data, _radius_cells(robot_radius, grid.resolution))
    return _extract(grid, navigable, touches, robot_xy, robot_radius, min_size)


def _radius_cells(robot_radius: float, resolution: float) -> int:
    return int(math.ceil(robot_radius / resolution))


def _masks(data: np.ndarray, rad: int) -> tuple[np.ndarray, np.ndarray]:
    """Navigable free space and the cells touching open unknown space, from (padded) int8 data."""
    free = ((data >= 0) & (data < OccupancyGrid.FREE_THRESHOLD)).astype(np.uint8)
    occ = (data >= OccupancyGrid.OCCUPIED_THRESHOLD).astype(np.uint8)
    # Cells neither free nor occupied (never seen, or still uncertain) count as unexplored.
    unknown = ((free == 0) & (occ == 0)).astype(np.uint8)
    if rad > 0:
        disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * rad + 1, 2 * rad + 1))
        occ_dil = cv2.dilate(occ, disk)
    else:
        occ_dil = occ
    navigable = free & (1 - occ_dil)
    # A contour pixel is on a frontier if it touches unknown space that is not dilated obstacle.
    open_unknown = unknown & (1 - occ_dil)
    touches = cv2.dilate(open_unknown, np.ones((3, 3), np.uint8))
    return navigable, touches


def _extract(
    grid: OccupancyGrid,
    navigable: np.ndarray,
    touches: np.ndarray,
    robot_xy: tuple[float, float],
    robot_radius: float,
    min_size: float,
) -> list[Frontier]:
    """Whole-map frontiers from padded masks (``navigable`` is not modified)."""
    rad = _radius_cells(robot_radius, grid.resolution)
    seed = _seed_cell(navigable, grid, robot_xy, rad + 2)
    if seed is None:
        return []
    h, w = navigable.shape
    ff_mask = np.zeros((h + 2, w + 2), dtype=np.uint8)
    cv2.floodFill(navigable, ff_mask, (seed[1], seed[0]), 1, flags=8 | cv2.FLOODFILL_MASK_ONLY | (1 << 8))
    region = ff_mask[1:-1, 1:-1]
    contours, _ = cv2.findContours(region, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    return _frontiers_of(grid, contours, touches.astype(bool), (0, 0), min_size)


_SQRT2 = math.sqrt(2.0)


def _frontiers_of(
    grid: OccupancyGrid,
    contours: tuple[np.ndarray, ...],
    touches: np.ndarray,
    offset: tuple[int, int],
    min_size: float,
) -> list[Frontier]:
    """Split the region's contours into frontier segments; ``offset`` maps contour to padded coords."""
    res = grid.resolution
    frontiers: list[Frontier] = []
    # Contours are 8-connected, so a run of n points spans at most (n - 1) * sqrt(2) cells: contours
    # and runs with fewer points than this cannot reach min_size and are dropped before any geometry
    # (most contours are specks). The margin keeps the exact test below the one that decides.
    n_min = max(1, math.floor((min_size * (1.0 - 1e-9) - res) / (_SQRT2 * res)) + 1)
    off = np.array(offset, dtype=np.int32)
    for contour in contours:
        if len(contour) < max(n_min, 2):
            continue
        pts = contour.reshape(-1, 2) + off  # (col, row) in the padded grid
        flags = touches[pts[:, 1], pts[:, 0]].astype(bool)
        for seg in _runs(pts, flags):
            if len(seg) < n_min:
                continue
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


@dataclass
class _State:
    """Per mapper history: padded masks at ``revision``, the flood-fill scratch mask, the last result."""

    revision: int
    navigable: np.ndarray
    touches: np.ndarray
    scratch: np.ndarray  # zero between calls
    last: tuple[float, tuple[int, int, int, int], np.ndarray, list[Frontier]] | None = None
    lock: threading.Lock = field(default_factory=threading.Lock)


_STATE: weakref.WeakKeyDictionary[MapHistory, dict[tuple[float, float], _State]] = weakref.WeakKeyDictionary()
_STATE_LOCK = threading.Lock()
_STATS = {"full": 0, "incremental": 0, "reused": 0}


def frontier_stats() -> dict[str, int]:
    """How mapper grids' masks were brought up to date so far: full, incremental, reused (result)."""
    return dict(_STATS)


def _padded_crop(data: np.ndarray, box: tuple[int, int, int, int]) -> np.ndarray:
    """Rows/cols ``box`` of the grid padded by one unknown cell (box in padded coordinates)."""
    r0, r1, c0, c1 = box
    out = np.full((r1 - r0, c1 - c0), -1, dtype=np.int8)
    h, w = data.shape
    sr0, sr1 = max(r0 - 1, 0), min(r1 - 1, h)
    sc0, sc1 = max(c0 - 1, 0), min(c1 - 1, w)
    if sr1 > sr0 and sc1 > sc0:
        out[sr0 + 1 - r0 : sr1 + 1 - r0, sc0 + 1 - c0 : sc1 + 1 - c0] = data[sr0:sr1, sc0:sc1]
    return out


def _extract_incremental(
    grid: MapGrid, history: MapHistory, robot_xy: tuple[float, float], robot_radius: float, min_size: float
) -> list[Frontier]:
    rad = _radius_cells(robot_radius, grid.resolution)
    key = (float(robot_radius), grid.resolution)
    padded_shape = (grid.shape[0] + 2, grid.shape[1] + 2)
    with _STATE_LOCK:
        entries = _STATE.setdefault(history, {})
        state = entries.get(key)
    if state is None and history.since(0, grid.revision) is not None:
        # Revision 0 is an all-unknown grid: nothing navigable, everything touches unknown space.
        rows, cols = history.initial_shape
        state = _State(
            0,
            np.zeros((rows + 2, cols + 2), np.uint8),
            np.ones((rows + 2, cols + 2), np.uint8),
            np.zeros((rows + 4, cols + 4), np.uint8),
        )
        with _STATE_LOCK:
            entries[key] = state
    if state is None or state.revision > grid.revision:
        # First call for this map, or an older grid than the kept masks: whole map, state kept.
        data = np.pad(grid.data, 1, constant_values=-1)
        navigable, touches = _masks(data, rad)
        if state is not None:
            return _extract(grid, navigable, touches, robot_xy, robot_radius, min_size)
        _STATS["full"] += 1
        scratch = np.zeros((padded_shape[0] + 2, padded_shape[1] + 2), np.uint8)
        state = _State(grid.revision, navigable, touches, scratch)
        with _STATE_LOCK:
            entries[key] = state
    with state.lock:
        if state.revision < grid.revision:
            events = history.since(state.revision, grid.revision)
            if events is None:
                data = np.pad(grid.data, 1, constant_values=-1)
                state.navigable, state.touches = _masks(data, rad)
                _STATS["full"] += 1
            else:
                _STATS["incremental"] += 1
                state.navigable, boxes = replay(events, state.navigable, 0, pad=1, copy=False)
                state.touches, _ = replay(events, state.touches, 0, pad=1, copy=False)
                # Both masks depend on data within rad + 1 cells: update box + that, from crops + that.
                reach = rad + 2
                padded = [(b[0] + 1, b[1] + 1, b[2] + 1, b[3] + 1) for b in boxes]
                for box in merge_boxes([expand_box(b, reach, padded_shape) for b in padded]):
                    crop = expand_box(box, reach, padded_shape)
                    nav, tch = _masks(_padded_crop(grid.data, crop), rad)
                    inner = (slice(box[0] - crop[0], box[1] - crop[0]), slice(box[2] - crop[2], box[3] - crop[2]))
                    state.navigable[box[0] : box[1], box[2] : box[3]] = nav[inner]
                    state.touches[box[0] : box[1], box[2] : box[3]] = tch[inner]
            if state.scratch.shape != (padded_shape[0] + 2, padded_shape[1] + 2):
                state.scratch = np.zeros((padded_shape[0] + 2, padded_shape[1] + 2), np.uint8)
            state.revision = grid.revision
            state.last = None
        return _region_frontiers(grid, state, robot_xy, rad, min_size)


def _region_frontiers(
    grid: MapGrid, state: _State, robot_xy: tuple[float, float], rad: int, min_size: float
) -> list[Frontier]:
    """Flood-fill the robot's region in the kept masks and trace it within its bounding box."""
    seed = _seed_cell(state.navigable, grid, robot_xy, rad + 2)
    if seed is None:
        return []
    last = state.last
    if last is not None and last[0] == min_size:
        y0, x0 = last[1][0], last[1][1]
        region = last[2]
        r, c = seed[0] - y0, seed[1] - x0
        if 0 <= r < region.shape[0] and 0 <= c < region.shape[1] and region[r, c]:
            _STATS["reused"] += 1
            return list(last[3])
    mask = state.scratch
    _, _, _, rect = cv2.floodFill(
        state.navigable, mask, (seed[1], seed[0]), 1, flags=8 | cv2.FLOODFILL_MASK_ONLY | (1 << 8)
    )
    x, y, w, h = rect
    # Mask pixel (i, j) is padded-grid cell (i - 1, j - 1); keep a frame of zeros around the region.
    region = mask[y : y + h + 2, x : x + w + 2].copy()
    mask[y : y + h + 2, x : x + w + 2] = 0
    contours, _ = cv2.findContours(region, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    frontiers = _frontiers_of(grid, contours, state.touches, (x - 1, y - 1), min_size)
    # The region in padded-grid coordinates: its crop starts at padded (y - 1, x - 1).
    state.last = (min_size, (y - 1, x - 1, h + 2, w + 2), region, frontiers)
    return list(frontiers)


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
