"""Nav2-style inflation layer: occupancy grid -> uint8 costmap.

Costs follow nav2_costmap_2d: 254 lethal on obstacle cells, 253 inscribed within the robot radius
(the robot's centre there means a collision), an exponential decay
``252 * exp(-cost_scaling * (d - robot_radius))`` out to the inflation radius, 0 beyond, and 255
for unknown cells (which, as with Nav2's default ``inflate_unknown: false``, only take the
inscribed or lethal cost, never the decaying one).

A grid published by the robot's mapper (:class:`~reasonnav.navigation.mapping.MapGrid`) is inflated
incrementally: the costmap of its previous revision is kept, and only the cells within the
inflation radius of a changed box are recomputed, from a crop one more inflation radius wide (the
exact Euclidean distance transform of the crop equals the whole map's wherever it matters, i.e.
up to the inflation radius). The result is bit-identical to inflating the whole map.
"""

from __future__ import annotations

import math
import sys
import threading
import weakref
from dataclasses import dataclass

import cv2
import numpy as np

from reasonnav.navigation.mapping import MapGrid, MapHistory, expand_box, merge_boxes, replay
from reasonnav.types import OccupancyGrid

FREE = 0
MAX_NON_OBSTACLE = 252
INSCRIBED = 253
LETHAL = 254
UNKNOWN = 255


class CostmapError(ValueError):
    """Bad input to the inflation layer."""


def obstacle_distance(grid: OccupancyGrid) -> np.ndarray:
    """Euclidean distance from every cell centre to the nearest occupied cell centre.

    Args:
        grid: occupancy grid.

    Returns:
        HxW float32 distances in metres (0 on occupied cells; large where there is no obstacle).
    """
    occ = grid.occupied_mask()
    if not occ.any():
        return np.full(grid.shape, np.float32(1e6), dtype=np.float32)
    src = np.where(occ, 0, 255).astype(np.uint8)
    dist = cv2.distanceTransform(src, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    return dist * np.float32(grid.resolution)


def inflate(
    grid: OccupancyGrid,
    robot_radius: float = 0.3,
    inflation_radius: float = 0.8,
    cost_scaling: float = 3.0,
    unknown_cost: int = UNKNOWN,
) -> np.ndarray:
    """Build the inflated costmap of an occupancy grid.

    Args:
        grid: the robot's occupancy grid (occupied where ``data >= OCCUPIED_THRESHOLD``).
        robot_radius: metres (the inscribed radius).
        inflation_radius: metres; beyond it the cost is 0.
        cost_scaling: 1/metres; decay rate of the inflation cost.
        unknown_cost: cost of unknown cells not within the inscribed radius of an obstacle.

    Returns:
        HxW uint8 costs, same indexing as ``grid.data`` (row 0 south); read-only (and shared by
        calls for the same revision) when ``grid`` is a mapper's :class:`MapGrid`.

    Raises:
        CostmapError: on a non-2D grid or negative radii.
    """
    if not isinstance(grid, OccupancyGrid) or grid.data.ndim != 2:
        raise CostmapError("inflate needs an OccupancyGrid with 2D data")
    if robot_radius < 0 or inflation_radius < 0 or cost_scaling < 0:
        raise CostmapError(
            f"radii and cost_scaling must be >= 0, got robot_radius={robot_radius}, "
            f"inflation_radius={inflation_radius}, cost_scaling={cost_scaling}"
        )
    if not 0 <= unknown_cost <= 255:
        raise CostmapError(f"unknown_cost must fit in uint8, got {unknown_cost}")
    history = grid.history if isinstance(grid, MapGrid) else None
    if history is None:
        return _inflate_data(grid.data, grid.resolution, robot_radius, inflation_radius, cost_scaling, unknown_cost)
    return _inflate_incremental(grid, history, robot_radius, inflation_radius, cost_scaling, unknown_cost)


@dataclass
class _Inflated:
    revision: int
    costs: np.ndarray  # read-only, handed out as is
    # The costmap handed out before and its revision: reused (updated in place) once nobody
    # holds it, so an update never copies the whole map.
    spare: np.ndarray | None = None
    spare_revision: int = 0


# One costmap per (mapper history, settings); entries go when the history does (a map reset).
_CACHE: weakref.WeakKeyDictionary[MapHistory, dict[tuple[float, ...], _Inflated]] = weakref.WeakKeyDictionary()
_CACHE_LOCK = threading.Lock()
_STATS = {"full": 0, "incremental": 0, "reused": 0}


def inflation_stats() -> dict[str, int]:
    """How mapper grids were inflated so far in this process: full, incremental, reused (unchanged)."""
    return dict(_STATS)


def _inflate_incremental(
    grid: MapGrid,
    history: MapHistory,
    robot_radius: float,
    inflation_radius: float,
    cost_scaling: float,
    unknown_cost: int,
) -> np.ndarray:
    """Update the cached costmap of the grid's history in the boxes changed since it was made."""
    key = (float(robot_radius), float(inflation_radius), float(cost_scaling), float(unknown_cost), grid.resolution)
    with _CACHE_LOCK:
        entry = _CACHE.setdefault(history, {}).get(key)
    if entry is None:
        # Revision 0 is an all-unknown grid, whose costmap is all unknown_cost: start from there
        # when the history still reaches back to it (a map inflated early in its life).
        base = np.full(history.initial_shape, unknown_cost, dtype=np.uint8)
        base.flags.writeable = False
        entry = _Inflated(0, base)
    events = history.since(entry.revision, grid.revision)
    if entry is not None and events == []:
        _STATS["reused"] += 1
        return entry.costs
    args = (grid.resolution, robot_radius, inflation_radius, cost_scaling, unknown_cost)
    costs = None
    boxes: list[tuple[int, int, int, int]] = []
    if entry is not None and events is not None:
        spare_events = None
        # Held only by the entry (and the call's argument): no caller holds it or a view of it.
        if entry.spare is not None and sys.getrefcount(entry.spare) == 2:
            spare_events = history.since(entry.spare_revision, grid.revision)
        if spare_events is not None and entry.spare is not None and entry.spare.shape == grid.shape and not any(
            kind == "shift" for kind, _ in spare_events
        ):
            costs = entry.spare
            costs.flags.writeable = True
            boxes = [p for _, p in spare_events]
        else:
            costs, boxes = replay(events, entry.costs, UNKNOWN)
        if costs.shape != grid.shape:
            costs = None
    if costs is None:
        _STATS["full"] += 1
        costs = _inflate_data(grid.data, *args)
    else:
        _STATS["incremental"] += 1
        # Costs depend on obstacles within the larger radius; crops one more radius wide are exact.
        reach = int(math.ceil(max(robot_radius, inflation_radius) / grid.resolution)) + 2
        for box in merge_boxes([expand_box(b, reach, grid.shape) for b in boxes]):
            crop = expand_box(box, reach, grid.shape)
            sub = _inflate_data(grid.data[crop[0] : crop[1], crop[2] : crop[3]], *args)
            costs[box[0] : box[1], box[2] : box[3]] = sub[
                box[0] - crop[0] : box[1] - crop[0], box[2] - crop[2] : box[3] - crop[2]
            ]
    costs.flags.writeable = False
    with _CACHE_LOCK:
        entries = _CACHE.setdefault(history, {})
        old = entries.get(key)
        if old is None or old.revision <= grid.revision:
            if len(entries) >= 4 and key not in entries:
                entries.pop(next(iter(entries)))
            if old is not None and old.costs is not costs:
                entries[key] = _Inflated(grid.revision, costs, old.costs, old.revision)
            else:
                entries[key] = _Inflated(grid.revision, costs)
    return costs


def _inflate_data(
    data: np.ndarray,
    resolution: float,
    robot_radius: float,
    inflation_radius: float,
    cost_scaling: float,
    unknown_cost: int,
) -> np.ndarray:
    """Whole-array inflation of int8 occupancy data (the reference the incremental path matches)."""
    occ = data >= OccupancyGrid.OCCUPIED_THRESHOLD
    if not occ.any():
        dist = np.full(data.shape, np.float32(1e6), dtype=np.float32)
    else:
        src = np.where(occ, 0, 255).astype(np.uint8)
        dist = cv2.distanceTransform(src, cv2.DIST_L2, cv2.DIST_MASK_PRECISE) * np.float32(resolution)
    # A little slack so a radius that is a whole number of cells is inclusive, as in Nav2.
    slack = np.float32(1e-4)
    decay = MAX_NON_OBSTACLE * np.exp(-cost_scaling * np.maximum(dist - robot_radius, 0.0))
    costs = np.where(dist <= inflation_radius + slack, decay, 0.0).astype(np.uint8)
    costs[dist <= robot_radius + slack] = INSCRIBED
    costs[occ] = LETHAL
    unknown = (data < 0) & (costs < INSCRIBED)
    costs[unknown] = unknown_cost
    return costs
