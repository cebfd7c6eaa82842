"""NavFn-style global planner: a Dijkstra wavefront over an inflated costmap, seeded at the goal.

Nav2's NavFn propagates a potential from the goal over the costmap (cell cost = neutral cost +
factor * costmap value, lethal and inscribed cells impassable, unknown cells optionally passable at a
high cost) until the wavefront reaches the start, then descends the potential from the start.

Here the wavefront is an exact Dijkstra on the 8-connected cell graph with Euclidean step lengths
(orthogonal 1, diagonal sqrt(2), each step costing its length times the mean weight of the two
cells), run by ``scipy.sparse.csgraph.dijkstra`` (compiled). Two exact speed-ups keep it near
C++ A* speed:

* the graph is reweighted by an admissible, consistent octile-distance potential towards the
  start (Johnson / A* reweighting), so a distance ``limit`` stops the wavefront once every cell
  that could lie on a cheaper path has been settled, as NavFn stops once it reaches the start;
* the search runs on a crop of the grid: any path cheaper than a bound L stays inside the
  ellipse ``octile(v, start) + octile(v, goal) <= L``, so the crop of that ellipse is enough. If
  the crop's answer exceeds L, L grows and the search is repeated, so the result is always the
  exact optimum over the whole grid.

The path is the steepest descent over the potential from the start (the Dijkstra predecessor
chain), in (row, col) cells; :func:`plan_path` wraps it in map-frame metres.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from reasonnav.navigation.costmap import INSCRIBED, UNKNOWN, inflate
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from reasonnav.types import OccupancyGrid, Pose2D

Cell = tuple[int, int]

# NavFn's cost model (nav2_navfn_planner/navfn.hpp): COST_NEUTRAL = 50, COST_FACTOR = 0.8.
NEUTRAL_COST = 50.0
COST_FACTOR = 0.8
# NavFn gives passable unknown cells COST_OBS - 1 = 253 (in its own units, where free is 50).
UNKNOWN_NAVFN_COST = 253.0

_SQRT2 = math.sqrt(2.0)
# (d_row, d_col) of the 8 neighbours, in CSR slot order.
_OFFSETS: tuple[tuple[int, int], ...] = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))


class PlannerError(ValueError):
    """Bad input to the planner (wrong array type or shape, start or goal outside the grid)."""


@dataclass
class PlannerConfig:
    """Settings of :func:`plan_path` (and the defaults of :func:`plan`).

    Attributes:
        robot_radius: metres; cells closer than this to an obstacle are impassable (inscribed).
        inflation_radius: metres over which the inflation cost decays.
        cost_scaling: 1/metres; exponential decay rate of the inflation cost (Nav2 default 3.0).
        allow_unknown: plan through never-observed cells (Nav2's ``allow_unknown``, default true).
        unknown_cost: NavFn-unit cost of a passable unknown cell (free space is ``NEUTRAL_COST``).
        goal_tolerance: metres; a goal in impassable space snaps to the nearest reachable free
            cell within this distance (Nav2's ``tolerance``).
        start_tolerance: metres; a start inside the inflated zone (robot brushing a wall) leaves it
            through the nearest passable cell within this distance.
    """

    robot_radius: float = 0.3
    inflation_radius: float = 0.8
    cost_scaling: float = 3.0
    allow_unknown: bool = True
    unknown_cost: float = UNKNOWN_NAVFN_COST
    goal_tolerance: float = 0.5
    start_tolerance: float = 0.5


def weights_from_costs(
    costs: np.ndarray, allow_unknown: bool = True, unknown_cost: float = UNKNOWN_NAVFN_COST
) -> np.ndarray:
    """Convert a uint8 costmap into per-cell traversal weights (free space = 1.0).

    Args:
        costs: HxW uint8 costmap (0 free ... 252, 253 inscribed, 254 lethal, 255 unknown).
        allow_unknown: whether unknown cells are passable.
        unknown_cost: NavFn-unit cost of a passable unknown cell.

    Returns:
        HxW float32 weights >= 1, ``inf`` where impassable.
    """
    costs = _check_costs(costs)
    lut = (NEUTRAL_COST + COST_FACTOR * np.arange(256, dtype=np.float64)) / NEUTRAL_COST
    lut[INSCRIBED:] = np.inf
    if allow_unknown:
        lut[UNKNOWN] = max(unknown_cost, NEUTRAL_COST) / NEUTRAL_COST
    return lut.astype(np.float32)[costs]


def plan(
    costs: np.ndarray,
    start: Cell,
    goal: Cell,
    allow_unknown: bool = True,
    unknown_cost: float = UNKNOWN_NAVFN_COST,
    goal_tolerance: float = 10.0,
    start_tolerance: float = 10.0,
) -> list[Cell] | None:
    """Plan a minimum-cost 8-connected path on a costmap.

    Args:
        costs: HxW uint8 costmap from :func:`reasonnav.navigation.costmap.inflate`, or HxW float
            weights (>= 1, ``inf`` impassable) used as they are.
        start: (row, col) of the robot.
        goal: (row, col) of the goal.
        allow_unknown: whether unknown (255) cells are passable (uint8 costmaps only).
        unknown_cost: NavFn-unit cost of a passable unknown cell (uint8 costmaps only).
        goal_tolerance: cells; an impassable goal snaps to the nearest reachable passable cell
            within this distance, else there is no path.
        start_tolerance: cells; an impassable start leaves through the nearest passable cell
            within this distance (the path then begins at the true start).

    Returns:
        The path as (row, col) cells from start to goal (both included), each step to one of the
        8 neighbours, or None when no path exists.

    Raises:
        PlannerError: on a malformed costmap or a start/goal outside the grid.
    """
    weights = _to_weights(costs, allow_unknown, unknown_cost)
    start = _check_cell(start, weights.shape, "start")
    goal = _check_cell(goal, weights.shape, "goal")
    passable = np.isfinite(weights)

    prefix: list[Cell] = []
    if not passable[start]:
        entry = _nearest_cell(passable, start, start_tolerance)
        if entry is None:
            return None
        prefix = _bresenham(start, entry)[:-1]
        start = entry
    if not passable[goal]:
        snapped = _nearest_reachable(passable, start, goal, goal_tolerance)
        if snapped is None:
            return None
        goal = snapped
    if start == goal:
        return prefix + [start]
    path = _search(weights, start, goal)
    if path is None:
        return None
    return prefix + path


def plan_path(
    grid: OccupancyGrid,
    start: Pose2D | tuple[float, float],
    goal: Pose2D | tuple[float, float],
    config: PlannerConfig | None = None,
    costs: np.ndarray | None = None,
) -> list[tuple[float, float]] | None:
    """Plan on an occupancy grid in map-frame metres.

    Args:
        grid: the robot's own occupancy grid.
        start: robot pose or (x, y), metres.
        goal: goal pose or (x, y), metres.
        config: planner settings; defaults to :class:`PlannerConfig`.
        costs: a precomputed costmap for ``grid`` (saves re-inflating); computed when omitted.

    Returns:
        (x, y) cell centres from start to goal in metres (the first point is the exact start, the
        last the goal cell's centre, or the snapped goal's), or None when there is no path.

    Raises:
        PlannerError: when start or goal lies outside the grid.
    """
    cfg = config or PlannerConfig()
    if costs is None:
        costs = inflate(grid, cfg.robot_radius, cfg.inflation_radius, cfg.cost_scaling)
    sx, sy = (start.x, start.y) if isinstance(start, Pose2D) else (float(start[0]), float(start[1]))
    gx, gy = (goal.x, goal.y) if isinstance(goal, Pose2D) else (float(goal[0]), float(goal[1]))
    cells = plan(
        costs,
        grid.world_to_cell(sx, sy),
        grid.world_to_cell(gx, gy),
        allow_unknown=cfg.allow_unknown,
        unknown_cost=cfg.unknown_cost,
        goal_tolerance=cfg.goal_tolerance / grid.resolution,
        start_tolerance=cfg.start_tolerance / grid.resolution,
    )
    if cells is None:
        return None
    points = [grid.cell_to_world(r, c) for r, c in cells]
    points[0] = (sx, sy)
    return points


def path_cost(costs: np.ndarray, path: Sequence[Sequence[float]]) -> float:
    """Cost of a (row, col) path under the planner's cost model.

    Consecutive points that are not 8-neighbours are joined by a Bresenham line first, so the
    cost of any polyline is comparable with the planner's: each unit step costs its Euclidean
    length (1 or sqrt 2) times the mean weight of its two cells.

    Args:
        costs: uint8 costmap (converted with unknown passable at the default cost) or float weights.
        path: (row, col) points.

    Returns:
        The cost, ``inf`` when the path crosses impassable cells or leaves the grid, 0 for a path
        of fewer than two points.
    """
    weights = _to_weights(costs, True, UNKNOWN_NAVFN_COST)
    if len(path) < 2:
        return 0.0
    cells = _densify([(int(round(p[0])), int(round(p[1]))) for p in path])
    arr = np.asarray(cells, dtype=np.int64)
    h, w = weights.shape
    if (arr[:, 0] < 0).any() or (arr[:, 0] >= h).any() or (arr[:, 1] < 0).any() or (arr[:, 1] >= w).any():
        return math.inf
    wv = weights[arr[:, 0], arr[:, 1]].astype(np.float64)
    steps = np.abs(np.diff(arr, axis=0)).sum(axis=1)
    lengths = np.where(steps == 2, _SQRT2, steps.astype(np.float64))
    return float(np.sum(lengths * 0.5 * (wv[:-1] + wv[1:])))


def path_length(path: Sequence[Sequence[float]]) -> float:
    """Euclidean length of a polyline, in the units of its points (cells or metres)."""
    if len(path) < 2:
        return 0.0
    arr = np.asarray(path, dtype=np.float64)
    return float(np.hypot(*np.diff(arr, axis=0).T).sum())


# ---------------------------------------------------------------------------------------------
# internals


def _search(weights: np.ndarray, start: Cell, goal: Cell) -> list[Cell] | None:
    """Exact minimum-cost path between two passable cells; None when disconnected."""
    h, w = weights.shape
    finite = weights[np.isfinite(weights)]
    w_min = float(finite.min()) if finite.size else 1.0
    straight = _octile(start, goal) * w_min
    bound = 1.3 * straight + 20.0 * w_min
    while True:
        full = _crop_box(start, goal, bound / w_min, (h, w)) == (0, h, 0, w)
        r0, r1, c0, c1 = (0, h, 0, w) if full else _crop_box(start, goal, bound / w_min, (h, w))
        local = weights[r0:r1, c0:c1]
        s = (start[0] - r0, start[1] - c0)
        g = (goal[0] - r0, goal[1] - c0)
        # Tight limits first (the wavefront stops early, like NavFn stopping at the start), growing
        # to the crop's bound; on the full grid the last try is unbounded, which settles whether
        # any path exists at all.
        limits = [lim for lim in (1.05 * straight + 4.0 * w_min, 1.2 * straight + 8.0 * w_min) if lim < bound]
        limits += [bound, math.inf] if full else [bound]
        result = None
        graph, pot = _reweighted_graph(local, s, w_min)
        for limit in limits:
            result = _run_dijkstra(graph, pot, s, g, limit)
            if result is not None:
                break
        if result is not None:
            cost, cells = result
            if full or cost <= bound:
                return [(r + r0, c + c0) for r, c in cells]
            bound = cost  # the crop's path is a valid upper bound: one more pass is exact
        elif full:
            return None
        else:
            bound *= 2.0


def _reweighted_graph(weights: np.ndarray, start: Cell, w_min: float) -> tuple[csr_matrix, np.ndarray]:
    """The 8-connected cost graph of a crop, reweighted by the octile potential towards ``start``.

    Built in float64 (the dtype scipy's Dijkstra runs in), so costs are exact.
    """
    h, w = weights.shape
    n = h * w
    wc = weights.astype(np.float64, copy=False)
    padded = np.pad(wc, 1, constant_values=np.inf)
    rows = np.abs(np.arange(h, dtype=np.float64) - start[0])[:, None]
    cols = np.abs(np.arange(w, dtype=np.float64) - start[1])[None, :]
    # Octile distance to the start: consistent for unit/sqrt2 steps of weight >= w_min.
    pot = (np.maximum(rows, cols) + (_SQRT2 - 1.0) * np.minimum(rows, cols)) * w_min
    pot_pad = np.pad(pot, 1, mode="edge")
    data = np.empty((h, w, 8), dtype=np.float64)
    tmp = np.empty((h, w), dtype=np.float64)
    for k, (dr, dc) in enumerate(_OFFSETS):
        # Work in a contiguous buffer, then one strided copy into the node-major CSR layout.
        np.add(wc, padded[1 + dr : 1 + dr + h, 1 + dc : 1 + dc + w], out=tmp)
        tmp *= 0.5 * (_SQRT2 if dr and dc else 1.0)
        tmp += pot_pad[1 + dr : 1 + dr + h, 1 + dc : 1 + dc + w]
        tmp -= pot
        data[:, :, k] = tmp
    data = data.reshape(-1)
    np.maximum(data, 0.0, out=data)  # rounding can leave tiny negatives on tight edges
    indices, indptr = _structure(h, w)
    return csr_matrix((data, indices, indptr), shape=(n, n)), pot


def _run_dijkstra(
    graph: csr_matrix, pot: np.ndarray, start: Cell, goal: Cell, limit: float
) -> tuple[float, list[Cell]] | None:
    """Dijkstra from ``goal`` on a reweighted graph, abandoned beyond true cost ``limit``."""
    w = pot.shape[1]
    si = start[0] * w + start[1]
    gi = goal[0] * w + goal[1]
    pot_goal = float(pot[goal])
    reduced_limit = limit - pot_goal if math.isfinite(limit) else np.inf
    dist, pred = dijkstra(graph, directed=True, indices=gi, return_predecessors=True, limit=max(reduced_limit, 0.0))
    if not math.isfinite(dist[si]):
        return None
    cost = float(dist[si]) + pot_goal  # undo the reweighting: d = d' + pot(goal) - pot(start)
    cells: list[Cell] = []
    node = si
    while node >= 0:
        cells.append(divmod(int(node), w))
        if node == gi:
            break
        node = int(pred[node])
    return cost, cells


_STRUCT_CACHE: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}


def _structure(h: int, w: int) -> tuple[np.ndarray, np.ndarray]:
    """CSR column indices and row pointers of the 8-neighbour grid graph (cached per shape)."""
    key = (h, w)
    if key not in _STRUCT_CACHE:
        n = h * w
        dtype = np.int32 if 8 * n < 2**31 else np.int64
        offs = np.array([dr * w + dc for dr, dc in _OFFSETS], dtype=dtype)
        idx = np.arange(n, dtype=dtype)[:, None] + offs[None, :]
        # Border slots point off the grid; their weights are inf, so any in-range index will do.
        np.clip(idx, 0, n - 1, out=idx)
        indptr = np.arange(0, 8 * n + 1, 8, dtype=dtype)
        if len(_STRUCT_CACHE) > 4:
            _STRUCT_CACHE.clear()
        _STRUCT_CACHE[key] = (idx.reshape(-1), indptr)
    return _STRUCT_CACHE[key]


def _crop_box(start: Cell, goal: Cell, bound_cells: float, shape: tuple[int, int]) -> tuple[int, int, int, int]:
    """Bounding box of {v : cheb(v, s) + cheb(v, g) <= bound}, which holds the octile ellipse."""
    h, w = shape
    half = bound_cells / 2.0
    mr = (start[0] + goal[0]) / 2.0
    mc = (start[1] + goal[1]) / 2.0
    r0 = max(0, int(math.floor(mr - half)) - 1)
    r1 = min(h, int(math.ceil(mr + half)) + 2)
    c0 = max(0, int(math.floor(mc - half)) - 1)
    c1 = min(w, int(math.ceil(mc + half)) + 2)
    return r0, r1, c0, c1


def _octile(a: Cell, b: Cell) -> float:
    dr, dc = abs(a[0] - b[0]), abs(a[1] - b[1])
    return max(dr, dc) + (_SQRT2 - 1.0) * min(dr, dc)


def _nearest_cell(mask: np.ndarray, cell: Cell, radius: float) -> Cell | None:
    """Nearest True cell of ``mask`` within ``radius`` cells of ``cell``."""
    r = int(math.ceil(radius))
    h, w = mask.shape
    r0, r1 = max(0, cell[0] - r), min(h, cell[0] + r + 1)
    c0, c1 = max(0, cell[1] - r), min(w, cell[1] + r + 1)
    rr, cc = np.nonzero(mask[r0:r1, c0:c1])
    if rr.size == 0:
        return None
    d2 = (rr + r0 - cell[0]) ** 2 + (cc + c0 - cell[1]) ** 2
    k = int(np.argmin(d2))
    if d2[k] > radius * radius:
        return None
    return int(rr[k] + r0), int(cc[k] + c0)


def _nearest_reachable(passable: np.ndarray, start: Cell, goal: Cell, radius: float) -> Cell | None:
    """Nearest passable cell within ``radius`` of ``goal`` in the same 8-connected region as ``start``."""
    labels, _ = ndimage.label(passable, structure=np.ones((3, 3), dtype=bool))
    lab = labels[start]
    if lab == 0:
        return None
    return _nearest_cell(labels == lab, goal, radius)


def _bresenham(a: Cell, b: Cell) -> list[Cell]:
    """Cells on the 8-connected line from a to b, both included."""
    r0, c0 = a
    r1, c1 = b
    dr, dc = abs(r1 - r0), abs(c1 - c0)
    sr = 1 if r1 >= r0 else -1
    sc = 1 if c1 >= c0 else -1
    err = dc - dr
    cells = [(r0, c0)]
    while (r0, c0) != (r1, c1):
        e2 = 2 * err
        if e2 > -dr:
            err -= dr
            c0 += sc
        if e2 < dc:
            err += dc
            r0 += sr
        cells.append((r0, c0))
    return cells


def _densify(path: list[Cell]) -> list[Cell]:
    out = [path[0]]
    for a, b in zip(path[:-1], path[1:], strict=True):
        if a == b:
            continue
        out.extend(_bresenham(a, b)[1:])
    return out


def _check_costs(costs: np.ndarray) -> np.ndarray:
    if not isinstance(costs, np.ndarray) or costs.ndim != 2 or costs.size == 0:
        raise PlannerError(f"costs must be a non-empty 2D numpy array, got {type(costs).__name__}")
    if costs.dtype != np.uint8:
        raise PlannerError(f"a costmap must be uint8, got {costs.dtype}")
    return costs


def _to_weights(costs: np.ndarray, allow_unknown: bool, unknown_cost: float) -> np.ndarray:
    if not isinstance(costs, np.ndarray) or costs.ndim != 2 or costs.size == 0:
        raise PlannerError(f"costs must be a non-empty 2D numpy array, got {type(costs).__name__}")
    if costs.dtype == np.uint8:
        return weights_from_costs(costs, allow_unknown, unknown_cost)
    if not np.issubdtype(costs.dtype, np.floating):
        raise PlannerError(f"costs must be a uint8 costmap or float weights, got {costs.dtype}")
    finite = costs[np.isfinite(costs)]
    if finite.size and finite.min() <= 0:
        raise PlannerError(f"float weights must be positive (inf for impassable), min is {finite.min()}")
    if np.isnan(costs).any():
        raise PlannerError("float weights contain NaN")
    return costs


def _check_cell(cell: Sequence[int], shape: tuple[int, int], name: str) -> Cell:
    try:
        r, c = int(cell[0]), int(cell[1])
    except (TypeError, ValueError, IndexError) as exc:
        raise PlannerError(f"{name} must be a (row, col) pair, got {cell!r}") from exc
    if not (0 <= r < shape[0] and 0 <= c < shape[1]):
        raise PlannerError(f"{name} {(r, c)} lies outside the {shape[0]}x{shape[1]} grid")
    return r, c
