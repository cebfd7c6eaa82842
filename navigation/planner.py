"""NavFn-style global planner: a goal-seeded wavefront over an inflated costmap.

Nav2's NavFn propagates a potential from the goal over the costmap (cell cost = neutral cost +
factor * costmap value, lethal and inscribed cells impassable, unknown cells optionally passable at a
high cost) until the wavefront reaches the start, then descends the potential from the start.

Here the wavefront is an exact Dijkstra on the 8-connected cell graph with Euclidean step lengths
(orthogonal 1, diagonal sqrt(2), each step costing its length times the mean weight of the two
cells), compiled with numba: a binary-heap search seeded at the goal, ordered by potential plus an
admissible, consistent octile-distance bound to the start (A*), stopped once the start is settled,
as NavFn stops once it reaches the start. Edge costs are computed on the fly from the cell weights,
so a query allocates only per-cell arrays. The result is the exact optimum over the whole grid.

The path is the steepest descent over the potential from the start (the predecessor chain), in
(row, col) cells; :func:`plan_path` wraps it in map-frame metres. The first call in a process loads
the compiled kernels from numba's on-disk cache (or compiles them, a few seconds, the first time
ever); :func:`warmup` does that up front.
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
    flips = _flips(start, goal)
    half, w_min = _half_weights(costs, allow_unknown, unknown_cost, flips)
    view = half[1:-1, 1:-1][:: -1 if flips[0] else 1, :: -1 if flips[1] else 1]  # the caller's frame

    prefix: list[Cell] = []
    passable: np.ndarray | None = None  # built only when the start or goal is blocked
    if not math.isfinite(view[start]):
        passable = np.isfinite(view)
        entry = _nearest_cell(passable, start, start_tolerance)
        if entry is None:
            return None
        prefix = _bresenham(start, entry)[:-1]
        start = entry
    if not math.isfinite(view[goal]):
        passable = np.isfinite(view) if passable is None else passable
        snapped = _nearest_reachable(passable, start, goal, goal_tolerance)
        if snapped is None:
            return None
        goal = snapped
    if start == goal:
        return prefix + [start]
    path = _search(half, start, goal, w_min, flips)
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

# pred is int32 and the node index shares a 64-bit heap key with the priority's float bits.
_MAX_CELLS = 2**31 - 1


def _search(half: np.ndarray, start: Cell, goal: Cell, w_min: float, flips: tuple[bool, bool]) -> list[Cell] | None:
    """Exact minimum-cost path between two passable cells; None when disconnected.

    ``half`` is the padded (and flipped, see :func:`_flips`) grid from :func:`_half_weights`.
    """
    h, w = half.shape[0] - 2, half.shape[1] - 2
    sr, sc = _flip_cell(start, (h, w), flips)
    gr, gc = _flip_cell(goal, (h, w), flips)
    cols = w + 2
    found, cells = _astar(half, (sr + 1) * cols + sc + 1, (gr + 1) * cols + gc + 1, w_min)
    if not found:
        return None
    if flips[0]:
        cells[:, 0] = h - 1 - cells[:, 0]
    if flips[1]:
        cells[:, 1] = w - 1 - cells[:, 1]
    return [(r, c) for r, c in cells.tolist()]


def _flips(start: Cell, goal: Cell) -> tuple[bool, bool]:
    """Row/column flips that put the start at a smaller flat index than the goal.

    Heap ties (equal priority to ~2^-28 relative) pop the smaller cell index first; with the start
    "before" the goal that steers the wavefront straight at it across uniform free space instead
    of flooding the whole band of equally short paths.
    """
    return start[0] > goal[0], start[1] > goal[1]


def _flip_cell(cell: Cell, shape: tuple[int, int], flips: tuple[bool, bool]) -> Cell:
    r, c = cell
    return (shape[0] - 1 - r if flips[0] else r, shape[1] - 1 - c if flips[1] else c)


@njit(cache=True, nogil=True)
def _astar(half: np.ndarray, s: int, t: int, w_min: float) -> tuple[bool, np.ndarray]:  # pragma: no cover - jit
    """Goal-seeded A* over padded half weights; ``s``, ``t`` are flat indices into ``half``.

    The wavefront grows from the goal ``t`` in order of potential + ``w_min`` * octile distance to
    the start (admissible and consistent for steps costing length times mean weight >= w_min);
    once the start is popped its potential is optimal. The heap holds one uint64 per entry: the
    float64 bits of the priority (monotone for non-negative floats) with the low mantissa bits
    replaced by the cell index, so ordering is exact to 2^-(52 - index bits) relative and a pop
    is one compare per child. No closed set: a popped entry is stale when the cell's current key
    is smaller; a cell improved later is simply pushed (and expanded) again.

    Returns:
        (found, path) with path an Nx2 int64 array of unpadded (row, col) from start to goal.
    """
    rows, cols = half.shape
    flat = half.ravel()
    n = rows * cols
    bits = 1
    while (1 << bits) < n:
        bits += 1
    low = np.uint64((1 << bits) - 1)
    high = ~low
    s_row = s // cols
    s_col = s - s_row * cols
    diag = math.sqrt(2.0)
    octile_k = diag - 1.0
    offs = np.array([-cols - 1, -cols, -cols + 1, -1, 1, cols - 1, cols, cols + 1], dtype=np.int64)
    lens = np.array([diag, 1.0, diag, 1.0, 1.0, diag, 1.0, diag], dtype=np.float64)
    d_rows = np.array([-1, -1, -1, 0, 0, 1, 1, 1], dtype=np.int64)
    d_cols = np.array([-1, 0, 1, -1, 1, -1, 0, 1], dtype=np.int64)
    pot = np.full(n, np.inf, dtype=np.float64)
    pred = np.empty(n, dtype=np.int32)
    fbuf = np.empty(1, dtype=np.float64)
    fbits = fbuf.view(np.uint64)  # float64 -> uint64 bit cast

    cap = 1 << 14
    heap = np.empty(cap, dtype=np.uint64)  # 4-ary min-heap
    t_row = t // cols
    dr = abs(t_row - s_row)
    dc = abs(t - t_row * cols - s_col)
    fbuf[0] = (max(dr, dc) + octile_k * min(dr, dc)) * w_min
    pot[t] = 0.0
    pred[t] = -1
    heap[0] = (fbits[0] & high) | np.uint64(t)
    size = 1
    found = False
    while size > 0:
        top = heap[0]
        size -= 1
        if size > 0:
            last = heap[size]
            i = 0
            while True:
                first = 4 * i + 1
                if first >= size:
                    break
                best = first
                best_key = heap[first]
                end = min(first + 4, size)
                for ch in range(first + 1, end):
                    if heap[ch] < best_key:
                        best = ch
                        best_key = heap[ch]
                if best_key < last:
                    heap[i] = best_key
                    i = best
                else:
                    break
            heap[i] = last
        u = np.int64(top & low)
        u_row = u // cols
        u_col = u - u_row * cols
        pu = pot[u]
        dr = abs(u_row - s_row)
        dc = abs(u_col - s_col)
        fbuf[0] = pu + (max(dr, dc) + octile_k * min(dr, dc)) * w_min
        if ((fbits[0] & high) | np.uint64(u)) < top:
            continue  # stale: the cell was reached more cheaply after this entry was pushed
        if u == s:
            found = True
            break
        wu = np.float64(flat[u])
        for k in range(8):
            v = u + offs[k]
            pv = pu + lens[k] * (wu + np.float64(flat[v]))  # inf on impassable cells and the border
            if pv < pot[v]:
                pot[v] = pv
                pred[v] = u
                dr = abs(u_row + d_rows[k] - s_row)
                dc = abs(u_col + d_cols[k] - s_col)
                fbuf[0] = pv + (max(dr, dc) + octile_k * min(dr, dc)) * w_min
                key = (fbits[0] & high) | np.uint64(v)
                if size == cap:
                    cap *= 2
                    grown = np.empty(cap, dtype=np.uint64)
                    grown[:size] = heap[:size]
                    heap = grown
                i = size
                size += 1
                while i > 0:
                    parent = (i - 1) >> 2
                    parent_key = heap[parent]
                    if key < parent_key:
                        heap[i] = parent_key
                        i = parent
                    else:
                        break
                heap[i] = key
    if not found:
        return False, np.empty((0, 2), dtype=np.int64)
    count = 1
    node = s
    while node != t:
        node = pred[node]
        count += 1
    path = np.empty((count, 2), dtype=np.int64)
    node = s
    for i in range(count):
        r = node // cols
        path[i, 0] = r - 1
        path[i, 1] = node - r * cols - 1
        if i + 1 < count:
            node = pred[node]
    return True, path


@njit(cache=True, nogil=True)
def _pad_lut(
    costs: np.ndarray, lut: np.ndarray, flip_r: bool, flip_c: bool
) -> tuple[np.ndarray, float]:  # pragma: no cover - jit
    """Half weights ``0.5 * lut[cost]`` (float32) in an impassable border, and the cheapest weight.

    Rows and/or columns are flipped as asked (see :func:`_flips`).
    """
    h, w = costs.shape
    half = np.full((h + 2, w + 2), np.inf, dtype=np.float32)
    hl = (np.float32(0.5) * lut).astype(np.float32)
    present = np.zeros(256, dtype=np.bool_)
    for r in range(h):
        rr = h - r if flip_r else r + 1
        for c in range(w):
            k = costs[r, c]
            present[k] = True
            half[rr, w - c if flip_c else c + 1] = hl[k]
    w_min = np.inf
    for k in range(256):
        if present[k] and lut[k] < w_min:
            w_min = np.float64(lut[k])
    return half, w_min


@njit(cache=True, nogil=True)
def _pad_float(
    weights: np.ndarray, flip_r: bool, flip_c: bool
) -> tuple[np.ndarray, float, bool]:  # pragma: no cover - jit
    """Half weights of float weights (same dtype, non-finite -> impassable) in an impassable border.

    Rows and/or columns are flipped as asked (see :func:`_flips`).

    Returns:
        (half, cheapest finite weight, whether any weight is NaN).
    """
    h, w = weights.shape
    half = np.full((h + 2, w + 2), np.inf, dtype=weights.dtype)
    w_min = np.inf
    has_nan = False
    for r in range(h):
        rr = h - r if flip_r else r + 1
        for c in range(w):
            x = weights[r, c]
            if np.isfinite(x):
                half[rr, w - c if flip_c else c + 1] = x * 0.5
                if x < w_min:
                    w_min = np.float64(x)
            elif np.isnan(x):
                has_nan = True
    return half, w_min, has_nan


def _half_weights(
    costs: np.ndarray, allow_unknown: bool, unknown_cost: float, flips: tuple[bool, bool] = (False, False)
) -> tuple[np.ndarray, float]:
    """Validate a costmap or float weights; return padded half weights and the cheapest weight."""
    _check_array(costs)
    if costs.size >= _MAX_CELLS:
        raise PlannerError(f"a {costs.shape[0]}x{costs.shape[1]} grid is too large for the planner (< 2^31 cells)")
    if costs.dtype == np.uint8:
        lut = _weight_lut(allow_unknown, unknown_cost)
        half, w_min = _pad_lut(np.ascontiguousarray(costs), lut, flips[0], flips[1])
    elif np.issubdtype(costs.dtype, np.floating):
        arr = costs if costs.dtype in (np.float32, np.float64) else costs.astype(np.float64)
        half, w_min, has_nan = _pad_float(np.ascontiguousarray(arr), flips[0], flips[1])
        if math.isfinite(w_min) and w_min <= 0:
            raise PlannerError(f"float weights must be positive (inf for impassable), min is {w_min}")
        if has_nan:
            raise PlannerError("float weights contain NaN")
    else:
        raise PlannerError(f"costs must be a uint8 costmap or float weights, got {costs.dtype}")
    return half, (w_min if math.isfinite(w_min) else 1.0)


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
