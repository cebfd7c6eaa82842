"""NavFn-style global planner: the NavFn cost model, solved exactly by A* in a growing window.

Nav2's NavFn propagates a potential from the goal over the costmap (cell cost = neutral cost +
factor * costmap value, lethal and inscribed cells impassable, unknown cells optionally passable at a
high cost) until the wavefront reaches the start, then descends the potential from the start.

Here the same cost model is solved exactly on the 8-connected cell graph with Euclidean step
lengths (orthogonal 1, diagonal sqrt(2), each step costing its length times the mean weight of the
two cells; the cost is symmetric, so searching from the start gives the same optimum as NavFn's
goal-seeded wavefront): A* compiled with numba, a binary heap ordered by potential plus an
admissible, consistent octile-distance bound to the goal, ties broken towards the goal. Edge costs
are computed on the fly from the cell weights. The search first runs in a window around start and
goal and widens it until the window's optimum provably beats every path leaving it, so a query
allocates and touches only the region it needs. The result is the exact optimum over the whole
grid (priorities are compared in fixed point, 2^-44 of a bound on the largest priority).

The path is the predecessor chain, in (row, col) cells; :func:`plan_path` wraps it in map-frame
metres. The first call in a process loads the compiled kernels from numba's on-disk cache (or
compiles them, a few seconds, the first time ever); :func:`warmup` does that up front.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy import ndimage

from reasonnav.navigation.costmap import INSCRIBED, UNKNOWN, inflate
from reasonnav.types import OccupancyGrid, Pose2D

Cell = tuple[int, int]

# NavFn's cost model (nav2_navfn_planner/navfn.hpp): COST_NEUTRAL = 50, COST_FACTOR = 0.8.
NEUTRAL_COST = 50.0
COST_FACTOR = 0.8
# NavFn gives passable unknown cells COST_OBS - 1 = 253 (in its own units, where free is 50).
UNKNOWN_NAVFN_COST = 253.0

_SQRT2 = math.sqrt(2.0)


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
    return _weight_lut(allow_unknown, unknown_cost)[costs]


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
    _check_array(costs)
    start = _check_cell(start, costs.shape, "start")
    goal = _check_cell(goal, costs.shape, "goal")
    w_min, w_max = _weight_range(costs, allow_unknown, unknown_cost)
    lut = _weight_lut(allow_unknown, unknown_cost) if costs.dtype == np.uint8 else None

    def passable_at(cell: Cell) -> bool:
        x = lut[costs[cell]] if lut is not None else costs[cell]
        return bool(math.isfinite(x))

    def passable_mask() -> np.ndarray:
        return np.isfinite(lut[costs]) if lut is not None else np.isfinite(costs)

    prefix: list[Cell] = []
    passable: np.ndarray | None = None  # built only when the start or goal is blocked
    if not passable_at(start):
        passable = passable_mask()
        entry = _nearest_cell(passable, start, start_tolerance)
        if entry is None:
            return None
        prefix = _bresenham(start, entry)[:-1]
        start = entry
    if not passable_at(goal):
        passable = passable_mask() if passable is None else passable
        snapped = _nearest_reachable(passable, start, goal, goal_tolerance)
        if snapped is None:
            return None
        goal = snapped
    if start == goal:
        return prefix + [start]
    path = _search(costs, start, goal, allow_unknown, unknown_cost, w_min, w_max)
    if path is None:
        return None
    return prefix + path


def warmup() -> float:
    """Load (or, the first time ever, compile) the planner's numba kernels; idempotent.

    Returns:
        Wall seconds it took (about 0 once warm).
    """
    t0 = time.perf_counter()
    costs = np.zeros((4, 4), dtype=np.uint8)
    plan(costs, (0, 0), (3, 3))
    plan(weights_from_costs(costs), (0, 0), (3, 3))
    plan(weights_from_costs(costs).astype(np.float64), (0, 0), (3, 3))
    return time.perf_counter() - t0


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

# pred is int32; heap keys carry a 44-bit fixed-point priority and 20 tie-break bits.
_MAX_CELLS = 2**31 - 1
_KEY_BITS = 44
_TIE_BITS = 20
# Window search: the first window is the start/goal box grown by this much (cells, and fraction of
# their octile distance); it doubles until the optimum inside it is proven global.
_WINDOW_MIN_MARGIN = 64
_WINDOW_MARGIN_FRACTION = 0.5
_STATS = {"queries": 0, "searches": 0, "whole_grid": 0}


def search_stats() -> dict[str, int]:
    """Counts so far in this process: queries, window searches run, searches over the whole grid."""
    return dict(_STATS)


def _octile(dr: np.ndarray | int, dc: np.ndarray | int) -> np.ndarray | float:
    dr, dc = np.abs(dr), np.abs(dc)
    return np.maximum(dr, dc) + (_SQRT2 - 1.0) * np.minimum(dr, dc)


def _search(
    costs: np.ndarray,
    start: Cell,
    goal: Cell,
    allow_unknown: bool,
    unknown_cost: float,
    w_min: float,
    w_max: float,
) -> list[Cell] | None:
    """Exact minimum-cost path between two passable cells; None when disconnected.

    The search runs in a window around the start and goal first. A path found there is the global
    optimum when its cost is no more than a lower bound on any path that leaves the window
    (``w_min`` times the octile distance via the nearest cell outside it); otherwise, or when the
    window holds no path, the window doubles, up to the whole grid. So a query's cost follows the
    region it needs, not the size of the map.
    """
    h, w = costs.shape
    d = float(_octile(start[0] - goal[0], start[1] - goal[1]))
    margin = max(_WINDOW_MIN_MARGIN, int(_WINDOW_MARGIN_FRACTION * d))
    lo_r, hi_r = min(start[0], goal[0]), max(start[0], goal[0]) + 1
    lo_c, hi_c = min(start[1], goal[1]), max(start[1], goal[1]) + 1
    _STATS["queries"] += 1
    if (min(h, hi_r + margin) - max(0, lo_r - margin)) * (min(w, hi_c + margin) - max(0, lo_c - margin)) > 0.5 * h * w:
        margin = max(h, w)  # most of the grid anyway: one search over all of it
    while True:
        r0, r1 = max(0, lo_r - margin), min(h, hi_r + margin)
        c0, c1 = max(0, lo_c - margin), min(w, hi_c + margin)
        whole = (r0, r1, c0, c1) == (0, h, 0, w)
        _STATS["searches"] += 1
        _STATS["whole_grid"] += whole
        weights = _window_weights(costs, (r0, r1, c0, c1), allow_unknown, unknown_cost)
        wh, ww = weights.shape
        n = wh * ww
        # Fixed-point priorities: any f is below w_max * sqrt2 * cells + the largest heuristic.
        f_bound = (w_max * _SQRT2 * n + w_min * _SQRT2 * (wh + ww)) * 1.01 + 1.0
        scale = float(2**_KEY_BITS - 1) / f_bound
        cap = max(1 << 16, n // 4)
        s_local, g_local = (start[0] - r0) * ww + start[1] - c0, (goal[0] - r0) * ww + goal[1] - c0
        while True:
            status, cost, cells = _astar(weights, s_local, g_local, w_min, scale, cap)
            if status != 2:
                break
            cap *= 4  # the heap outgrew its buffer: rare, rerun with room to spare
        bound = math.inf if whole else _exit_bound(start, goal, (r0, r1, c0, c1), (h, w))
        if status == 1 and cost <= w_min * bound:
            cells[:, 0] += r0
            cells[:, 1] += c0
            return [(r, c) for r, c in cells.tolist()]
        if whole:
            return None
        # Each cell of margin lengthens every path through the ring by at least one cell, so this
        # margin proves the found cost optimal (unless the optimum itself leaves the window).
        needed = math.ceil(cost / w_min - bound) + 8 if status == 1 else margin
        margin = max(2 * margin, margin + needed)
        grown = (min(h, hi_r + margin) - max(0, lo_r - margin)) * (min(w, hi_c + margin) - max(0, lo_c - margin))
        if grown > 0.5 * h * w:
            margin = max(h, w)  # nearly the whole grid: search it all at once


def _exit_bound(start: Cell, goal: Cell, box: tuple[int, int, int, int], shape: tuple[int, int]) -> float:
    """Least octile length of a start-goal path through a cell just outside ``box`` (inf if none)."""
    r0, r1, c0, c1 = box
    best = math.inf
    rows = np.arange(max(r0 - 1, 0), min(r1 + 1, shape[0]))
    cols = np.arange(max(c0 - 1, 0), min(c1 + 1, shape[1]))
    ring: list[tuple[np.ndarray, np.ndarray]] = []
    if r0 > 0:
        ring.append((np.full(cols.size, r0 - 1), cols))
    if r1 < shape[0]:
        ring.append((np.full(cols.size, r1), cols))
    if c0 > 0:
        ring.append((rows, np.full(rows.size, c0 - 1)))
    if c1 < shape[1]:
        ring.append((rows, np.full(rows.size, c1)))
    for rr, cc in ring:
        if rr.size:
            total = _octile(rr - start[0], cc - start[1]) + _octile(rr - goal[0], cc - goal[1])
            best = min(best, float(np.min(total)))
    return best


@njit(cache=True, nogil=True)
def _astar(
    weights: np.ndarray, s: int, t: int, w_min: float, scale: float, cap: int
) -> tuple[int, float, np.ndarray]:  # pragma: no cover - jit
    """A* from ``s`` to ``t`` (flat indices) over a 2D array of cell weights (``inf`` impassable).

    Priority: potential (cost from the start) + ``w_min`` * octile distance to the goal, an
    admissible and consistent bound for steps costing length times mean weight >= w_min. A 4-ary
    heap holds uint64 keys (the priority in 44-bit fixed point, then the Chebyshev distance to the
    goal in cells, so equal priorities pop the node nearest the goal first: no flooding of plateaus
    of equal cost) beside int32 cells. A cell is expanded when its newest entry pops; older entries
    of it (pushed before it was reached more cheaply) are stale and skipped. Cells outside the
    array are skipped by a bounds check (no padded copy). No predecessor array: the path walks back
    from the goal through neighbours whose potential plus the step equals the cell's own, bit for
    bit, as it was computed.

    Returns:
        (status, cost, path): status 1 found, 0 no path, 2 the heap needs more than ``cap``
        entries; path an Nx2 int64 array of (row, col) from start to goal.
    """
    rows, cols = weights.shape
    n = rows * cols
    t_row = t // cols
    t_col = t - t_row * cols
    diag = math.sqrt(2.0)
    okk = (diag - 1.0) * w_min
    tie_max = (1 << 20) - 1
    inv_cols = 1.0 / cols
    pot = np.full(n, np.inf, dtype=np.float64)
    closed = np.zeros(n, dtype=np.uint8)
    hk = np.empty(cap, dtype=np.uint64)
    hv = np.empty(cap, dtype=np.int32)
    s_row = s // cols
    dr = abs(s_row - t_row)
    dc = abs(s - s_row * cols - t_col)
    hs = max(dr, dc) * w_min + okk * min(dr, dc)
    pot[s] = 0.0
    hk[0] = np.uint64((np.int64(hs * scale) << 20) | min(max(dr, dc), tie_max))
    hv[0] = s
    size = 1
    found = False
    while size > 0:
        u = np.int64(hv[0])
        size -= 1
        if size > 0:
            lk = hk[size]
            lv = hv[size]
            i = 0
            while True:
                c = 4 * i + 1
                if c >= size:
                    break
                ck = hk[c]
                end = min(c + 4, size)
                for q in range(c + 1, end):
                    kq = hk[q]
                    if kq < ck:
                        c = q
                        ck = kq
                if ck < lk:
                    hk[i] = ck
                    hv[i] = hv[c]
                    i = c
                else:
                    break
            hk[i] = lk
            hv[i] = lv
        if closed[u]:
            continue  # stale: the cell was reached more cheaply after this entry was pushed
        closed[u] = 1
        pu = pot[u]
        u_row = np.int64((u + 0.5) * inv_cols)  # exact: the fraction stays within (0, 1)
        u_col = u - u_row * cols
        if u == t:
            found = True
            break
        wu = 0.5 * np.float64(weights[u_row, u_col])
        for k in range(8):
            if k == 0:
                rr = u_row - 1
                cc = u_col - 1
                ln = diag
            elif k == 1:
                rr = u_row - 1
                cc = u_col
                ln = 1.0
            elif k == 2:
                rr = u_row - 1
                cc = u_col + 1
                ln = diag
            elif k == 3:
                rr = u_row
                cc = u_col - 1
                ln = 1.0
            elif k == 4:
                rr = u_row
                cc = u_col + 1
                ln = 1.0
            elif k == 5:
                rr = u_row + 1
                cc = u_col - 1
                ln = diag
            elif k == 6:
                rr = u_row + 1
                cc = u_col
                ln = 1.0
            else:
                rr = u_row + 1
                cc = u_col + 1
                ln = diag
            if rr < 0 or rr >= rows or cc < 0 or cc >= cols:
                continue
            v = rr * cols + cc
            pv = pu + ln * (wu + 0.5 * np.float64(weights[rr, cc]))  # inf on impassable cells
            if pv < pot[v]:
                pot[v] = pv
                closed[v] = 0  # reopened if it was expanded (only through quantised priorities)
                dr = abs(rr - t_row)
                dc = abs(cc - t_col)
                big = max(dr, dc)
                key = np.uint64(
                    (np.int64((pv + (big * w_min + okk * min(dr, dc))) * scale) << 20) | min(big, tie_max)
                )
                if size == cap:
                    return 2, math.inf, np.empty((0, 2), dtype=np.int64)
                i = size
                size += 1
                while i > 0:
                    p = (i - 1) >> 2
                    pk = hk[p]
                    if key < pk:
                        hk[i] = pk
                        hv[i] = hv[p]
                        i = p
                    else:
                        break
                hk[i] = key
                hv[i] = v
    if not found:
        return 0, math.inf, np.empty((0, 2), dtype=np.int64)
    # Walk back from the goal: a parent is a neighbour whose potential plus the step is exactly ours.
    d_rows = np.array([-1, -1, -1, 0, 0, 1, 1, 1], dtype=np.int64)
    d_cols = np.array([-1, 0, 1, -1, 1, -1, 0, 1], dtype=np.int64)
    lens = np.array([diag, 1.0, diag, 1.0, 1.0, diag, 1.0, diag])
    buf = np.empty(min(n, 1 << 20), dtype=np.int64)
    buf[0] = t
    count = 1
    node = t
    while node != s:
        r = node // cols
        c = node - r * cols
        pn = pot[node]
        wn = 0.5 * np.float64(weights[r, c])
        best = -1
        bestp = np.inf
        for k in range(8):
            rr = r + d_rows[k]
            cc = c + d_cols[k]
            if rr < 0 or rr >= rows or cc < 0 or cc >= cols:
                continue
            v = rr * cols + cc
            pv = pot[v]
            if pv < pn:
                # The parent computed pn as pot[parent] + len * (w_parent + w_child), in that order.
                if pv + lens[k] * (0.5 * np.float64(weights[rr, cc]) + wn) == pn:
                    best = v
                    break
                if pv < bestp:
                    bestp = pv
                    best = v
        node = best
        if count == buf.size:
            grown = np.empty(buf.size * 2, dtype=np.int64)
            grown[:count] = buf[:count]
            buf = grown
        buf[count] = node
        count += 1
    path = np.empty((count, 2), dtype=np.int64)
    for i in range(count):
        node = buf[count - 1 - i]
        r = node // cols
        path[i, 0] = r
        path[i, 1] = node - r * cols
    return 1, pot[t], path


@njit(cache=True, nogil=True)
def _float_range(weights: np.ndarray) -> tuple[float, float, bool]:  # pragma: no cover - jit
    """(cheapest finite weight, dearest finite weight, whether any weight is NaN)."""
    w_min = np.inf
    w_max = 0.0
    has_nan = False
    h, w = weights.shape
    for r in range(h):
        for c in range(w):
            x = weights[r, c]
            if np.isfinite(x):
                if x < w_min:
                    w_min = np.float64(x)
                if x > w_max:
                    w_max = np.float64(x)
            elif np.isnan(x):
                has_nan = True
            elif x < 0:
                w_min = -np.inf  # -inf: reported as a non-positive weight
    return w_min, w_max, has_nan


def _weight_range(costs: np.ndarray, allow_unknown: bool, unknown_cost: float) -> tuple[float, float]:
    """Validate a costmap or float weights; return the cheapest and dearest finite weights."""
    _check_array(costs)
    if costs.size >= _MAX_CELLS:
        raise PlannerError(f"a {costs.shape[0]}x{costs.shape[1]} grid is too large for the planner (< 2^31 cells)")
    if costs.dtype == np.uint8:
        # Weights grow with the cost, so cost 0 bounds them from below whether or not it occurs.
        lut = _weight_lut(allow_unknown, unknown_cost)
        finite = lut[np.isfinite(lut)]
        return float(finite.min()), float(finite.max())
    if np.issubdtype(costs.dtype, np.floating):
        arr = costs if costs.dtype in (np.float32, np.float64) else costs.astype(np.float64)
        w_min, w_max, has_nan = _float_range(arr)
        if has_nan:
            raise PlannerError("float weights contain NaN")
        if w_min <= 0:
            raise PlannerError(f"float weights must be positive (inf for impassable), min is {w_min}")
        return (w_min, w_max) if math.isfinite(w_min) else (1.0, 1.0)
    raise PlannerError(f"costs must be a uint8 costmap or float weights, got {costs.dtype}")


def _window_weights(
    costs: np.ndarray, box: tuple[int, int, int, int], allow_unknown: bool, unknown_cost: float
) -> np.ndarray:
    """Cell weights of the window ``box`` = (r0, r1, c0, c1) of a validated costmap (a view for floats)."""
    r0, r1, c0, c1 = box
    if costs.dtype == np.uint8:
        return _weight_lut(allow_unknown, unknown_cost)[costs[r0:r1, c0:c1]]
    arr = costs if costs.dtype in (np.float32, np.float64) else costs.astype(np.float64)
    return arr[r0:r1, c0:c1]


def _weight_lut(allow_unknown: bool, unknown_cost: float) -> np.ndarray:
    """float32 weight of each uint8 cost (``inf`` where impassable)."""
    lut = (NEUTRAL_COST + COST_FACTOR * np.arange(256, dtype=np.float64)) / NEUTRAL_COST
    lut[INSCRIBED:] = np.inf
    if allow_unknown:
        lut[UNKNOWN] = max(unknown_cost, NEUTRAL_COST) / NEUTRAL_COST
    return lut.astype(np.float32)


def _check_array(costs: object) -> None:
    if not isinstance(costs, np.ndarray) or costs.ndim != 2 or costs.size == 0:
        raise PlannerError(f"costs must be a non-empty 2D numpy array, got {type(costs).__name__}")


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
    structure = np.ones((3, 3), dtype=bool)
    nearest = _nearest_cell(passable, goal, radius)
    if nearest is None:
        return None
    # Usually the nearest passable cell is connected to the start within a window around both:
    # then it is the answer, found without labelling the whole map.
    h, w = passable.shape
    d = float(_octile(start[0] - goal[0], start[1] - goal[1]))
    margin = max(_WINDOW_MIN_MARGIN, int(_WINDOW_MARGIN_FRACTION * d))
    r0, r1 = max(0, min(start[0], nearest[0]) - margin), min(h, max(start[0], nearest[0]) + margin + 1)
    c0, c1 = max(0, min(start[1], nearest[1]) - margin), min(w, max(start[1], nearest[1]) + margin + 1)
    local, _ = ndimage.label(passable[r0:r1, c0:c1], structure=structure)
    lab = local[start[0] - r0, start[1] - c0]
    if lab and lab == local[nearest[0] - r0, nearest[1] - c0]:
        return nearest
    labels, _ = ndimage.label(passable, structure=structure)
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
