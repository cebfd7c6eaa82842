"""Log-odds occupancy mapping from 2D lidar scans (the mapping half of slam_toolbox).

The robot's pose is taken as given (the simulator's localisation, or a SLAM estimate on a real
robot). Each scan is integrated in one vectorised pass: every ray is sampled at sub-cell spacing
from the scan pose; cells along the ray get ``l_free``, the cell of the return gets ``l_occ``, each
cell at most once per scan (an occupied observation wins over a free one in the same scan), and
log-odds are clamped. Rays with no return (inf, or beyond ``range_max``) clear free space up to
``min(range_max, max_range)``.

The pipeline is incremental: a scan touches only the cells of its window, and only those cells get
their probability (the published int8 value) recomputed. Every change of a published value is
recorded in the mapper's :class:`MapHistory` as a box of cells (and every growth of the grid as a
shift), and :meth:`OccupancyMapper.grid` returns a :class:`MapGrid` that names its revision, so
the inflation layer and frontier extraction can update their own results in the changed boxes
only instead of redoing the whole map (see ``navigation/costmap.py``, ``perception/frontiers.py``).
"""

from __future__ import annotations

import math
import sys
import threading
from collections import deque
from dataclasses import dataclass

import numpy as np
from numba import njit

from reasonnav.types import LaserScan, OccupancyGrid, Pose2D


class MappingError(ValueError):
    """Bad mapper configuration or scan."""


@dataclass
class MappingConfig:
    """Occupancy-mapping settings.

    Attributes:
        resolution: metres per cell (slam_toolbox default 0.05).
        l_occ: log-odds added to a cell holding a return.
        l_free: log-odds added to a cell a ray passed through (negative).
        clamp: (min, max) log-odds, so the map can still change its mind.
        max_range: metres; returns are only trusted (and free space only cleared) this far.
        step: ray sampling interval as a fraction of a cell (< 1 so no crossed cell is skipped
            on straight runs; corner-grazed cells may be).
        hit_depth: how far (fraction of a cell) past the return point the occupied cell is looked
            up, so a return lying exactly on a cell edge marks the cell behind the surface.
        grow_margin: metres of headroom added around the data when a growing map is enlarged.
    """

    resolution: float = 0.05
    l_occ: float = 0.85
    l_free: float = -0.4
    clamp: tuple[float, float] = (-4.0, 4.0)
    max_range: float = 12.0
    step: float = 0.7
    hit_depth: float = 0.25
    grow_margin: float = 5.0

#: A box of cells ``(r0, r1, c0, c1)``, half-open, in the grid's (row, col) coordinates.
Box = tuple[int, int, int, int]


class MapHistory:
    """What changed between revisions of one mapper's grid (since its last reset).

    Each revision is one event: ``("box", (r0, r1, c0, c1))``, cells whose published value may have
    changed, or ``("shift", (dr, dc, rows, cols))``, the grid grew to ``rows`` x ``cols`` with the old
    cells moved by ``(dr, dc)``. Only the last ``limit`` events are kept; older revisions cannot be
    replayed (consumers then recompute everything). Revision 0 is a grid of ``shape`` with every
    cell unknown.

    Args:
        limit: events kept.
        shape: the grid's shape at revision 0.
    """

    def __init__(self, limit: int = 4096, shape: tuple[int, int] = (0, 0)) -> None:
        self.revision = 0
        #: Grid shape at revision 0, when every cell is unknown: consumers may start from there.
        self.initial_shape = shape
        self._events: deque[tuple[int, str, tuple[int, int, int, int]]] = deque(maxlen=limit)
        self._lock = threading.Lock()

    def record(self, kind: str, payload: tuple[int, int, int, int]) -> int:
        """Append an event; returns the new revision."""
        with self._lock:
            self.revision += 1
            self._events.append((self.revision, kind, payload))
            return self.revision

    def since(self, revision: int, until: int) -> list[tuple[str, tuple[int, int, int, int]]] | None:
        """Events after ``revision`` up to and including ``until``, oldest first.

        Returns:
            The events, or None when some of them are no longer kept (or ``until < revision``).
        """
        if until < revision:
            return None
        if until == revision:
            return []
        with self._lock:
            if not self._events or self._events[0][0] > revision + 1:
                return None
            # Revisions are consecutive and the wanted ones are the newest: walk back from the end.
            out: list[tuple[str, tuple[int, int, int, int]]] = []
            for rev, kind, payload in reversed(self._events):
                if rev <= revision:
                    break
                if rev <= until:
                    out.append((kind, payload))
            out.reverse()
            return out


class MapGrid(OccupancyGrid):
    """An occupancy grid published by an :class:`OccupancyMapper`, with its place in the history.

    ``history`` and ``revision`` are plain attributes, not dataclass fields, so a grid rebuilt with
    ``dataclasses.replace`` (whose data may differ) is an ordinary grid without them. The data
    array is read-only: consumers cache results per revision.
    """

    history: MapHistory | None = None
    revision: int = -1


def expand_box(box: Box, margin: int, shape: tuple[int, int]) -> Box:
    """``box`` grown by ``margin`` cells on every side, clipped to a grid of ``shape``."""
    return (
        max(0, box[0] - margin),
        min(shape[0], box[1] + margin),
        max(0, box[2] - margin),
        min(shape[1], box[3] + margin),
    )


def merge_boxes(boxes: list[Box]) -> list[Box]:
    """Merge boxes whose union box is no larger than the two apart (so overlaps are done once).

    Args:
        boxes: half-open (r0, r1, c0, c1) boxes.

    Returns:
        Boxes covering at least the same cells, none of them empty.
    """

    def area(b: Box) -> int:
        return max(0, b[1] - b[0]) * max(0, b[3] - b[2])

    out: list[Box] = []
    for box in boxes:
        if area(box) == 0:
            continue
        cur = box
        merged = True
        while merged:
            merged = False
            for i, other in enumerate(out):
                union = (min(cur[0], other[0]), max(cur[1], other[1]), min(cur[2], other[2]), max(cur[3], other[3]))
                if area(union) <= area(cur) + area(other):
                    out.pop(i)
                    cur = union
                    merged = True
                    break
        out.append(cur)
    return out


def replay(
    events: list[tuple[str, tuple[int, int, int, int]]],
    array: np.ndarray,
    fill: int | float,
    pad: int = 0,
    copy: bool = True,
) -> tuple[np.ndarray, list[Box]]:
    """Apply a history's growth shifts to a cached per-cell array; collect the changed boxes.

    Args:
        events: from :meth:`MapHistory.since`.
        array: a consumer's per-cell result for the older revision (not modified unless ``copy``
            is False).
        fill: value for cells the grid gained (they are in the returned boxes anyway).
        pad: cells of padding the consumer's array has around the grid on every side.
        copy: when False and the grid did not grow, ``array`` itself is returned (to update in place).

    Returns:
        (the array, copied, in the newer revision's shape; the changed boxes in its coordinates).
    """
    out = array.copy() if copy or any(kind == "shift" for kind, _ in events) else array
    boxes: list[Box] = []
    for kind, p in events:
        if kind == "shift":
            dr, dc, rows, cols = p
            grown = np.full((rows + 2 * pad, cols + 2 * pad), fill, dtype=out.dtype)
            grown[dr : dr + out.shape[0], dc : dc + out.shape[1]] = out
            out = grown
            boxes = [(b[0] + dr, b[1] + dr, b[2] + dc, b[3] + dc) for b in boxes]
        else:
            boxes.append(p)
    return out, boxes


def occupancy_values(logodds: np.ndarray) -> np.ndarray:
    """Published cell values of log-odds: ``round(100 * P(occupied))`` as int8 (0..100).

    The same expression is used on a scan's touched cells and on a whole map, so the two agree
    bit for bit.
    """
    prob = 1.0 / (1.0 + np.exp(-logodds))
    return np.rint(prob * 100.0).astype(np.int8)


@dataclass
class ScanWindow:
    """One scan rasterised into a square window of the grid's cells.

    Attributes:
        r0: grid row of the window's row 0 (may be negative or beyond the grid).
        c0: grid column of the window's column 0.
        free: window-sized bool mask of cells a ray passed through (hit cells excluded).
        hit: window-sized bool mask of cells holding a return.
    """

    r0: int
    c0: int
    free: np.ndarray
    hit: np.ndarray


def rasterize_scan(
    scan: LaserScan, pose: Pose2D, origin: tuple[float, float], config: MappingConfig
) -> ScanWindow | None:
    """Cells a scan taken at ``pose`` observes, in a window around the pose (no grid needed).

    Args:
        scan: the lidar scan; angles relative to the robot heading, ranges in metres.
        pose: map-frame pose of the lidar (``scan.pose`` normally; a SLAM estimate otherwise).
        origin: map-frame (x, y) of the grid's cell (0, 0) corner, metres.
        config: mapping settings (resolution, range limit, sampling).

    Returns:
        The window, or None for a scan without rays.

    Raises:
        MappingError: on a malformed scan.
    """
    geo = _scan_geometry(scan, pose, origin, config)
    if geo is None:
        return None
    wr0, wc0, wn, lx, ly, cos32, sin32, t, limit, hx, hy = geo
    free_m = np.zeros((wn, wn), dtype=bool)
    _mark_free(free_m, lx, ly, cos32, sin32, t, limit)
    hit_m = np.zeros((wn, wn), dtype=bool)
    hit_m[hy, hx] = True
    free_m &= ~hit_m
    return ScanWindow(r0=wr0, c0=wc0, free=free_m, hit=hit_m)


_Geometry = tuple[
    int, int, int, np.float32, np.float32, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray
]


def _scan_geometry(
    scan: LaserScan, pose: Pose2D, origin: tuple[float, float], config: MappingConfig
) -> _Geometry | None:
    """Window placement, ray directions, free-sample limits and hit cells of a scan (float32)."""
    cfg = config
    res = cfg.resolution
    ranges = np.asarray(scan.ranges, dtype=np.float64).reshape(-1)
    if ranges.size == 0:
        return None
    if scan.range_max <= 0 or not math.isfinite(scan.angle_increment):
        raise MappingError(f"scan needs range_max > 0 and a finite angle_increment, got {scan.range_max}")
    reach = min(scan.range_max, cfg.max_range)
    ranges = np.where(np.isnan(ranges), np.inf, ranges)
    hit = np.isfinite(ranges) & (ranges < reach) & (ranges >= 0)
    length = np.where(hit, ranges, reach)

    px, py, yaw = pose.x, pose.y, pose.yaw
    ang = yaw + scan.angle_min + scan.angle_increment * np.arange(ranges.size)
    cos, sin = np.cos(ang), np.sin(ang)
    ox, oy = origin

    # A local window covering the whole scan reach, in cell units.
    wr0 = int(math.floor((py - oy) / res - reach / res)) - 2
    wc0 = int(math.floor((px - ox) / res - reach / res)) - 2
    wn = int(math.ceil(2.0 * reach / res)) + 5
    lx = np.float32((px - ox) / res - wc0)
    ly = np.float32((py - oy) / res - wr0)

    # Free samples: t in [0, length) at sub-cell spacing along every ray (cell units).
    dt = cfg.step
    n_steps = int(math.ceil(float(length.max()) / res / dt)) + 1
    t = np.arange(n_steps, dtype=np.float32) * np.float32(dt)
    cos32, sin32 = cos.astype(np.float32), sin.astype(np.float32)
    limit = (length / res - 0.5 * dt).astype(np.float32)

    # Hit cells: a little past the return point, inside the surface.
    hl = (length[hit] / res + cfg.hit_depth).astype(np.float32)
    hx = (lx + hl * cos32[hit]).astype(np.int32)
    hy = (ly + hl * sin32[hit]).astype(np.int32)
    return wr0, wc0, wn, lx, ly, cos32, sin32, t, limit, hx, hy


@njit(cache=True, nogil=True)
def _mark_free(
    free: np.ndarray, lx: np.float32, ly: np.float32, cos: np.ndarray, sin: np.ndarray, t: np.ndarray, limit: np.ndarray
) -> None:  # pragma: no cover - jit
    """Mark the cells of the samples ``t[j] < limit[i]`` along every ray ``i``.

    All arithmetic is float32, as numpy's ``lx + outer(cos, t)`` does it, so the cells are the same.
    """
    for i in range(cos.size):
        ci = cos[i]
        si = sin[i]
        lim = limit[i]
        for j in range(t.size):
            tj = t[j]
            if not tj < lim:
                break
            x = np.int32(lx + ci * tj)  # window coords are >= 0, so int() is floor
            y = np.int32(ly + si * tj)
            free[y, x] = True


@njit(cache=True, nogil=True)
def _fuse_scan(
    logodds: np.ndarray,
    wr0: int,
    wc0: int,
    wn: int,
    lx: np.float32,
    ly: np.float32,
    cos: np.ndarray,
    sin: np.ndarray,
    t: np.ndarray,
    limit: np.ndarray,
    hx: np.ndarray,
    hy: np.ndarray,
    l_free: np.float32,
    l_occ: np.float32,
    lo_min: np.float32,
    lo_max: np.float32,
) -> np.ndarray:  # pragma: no cover - jit
    """Add one scan's log-odds to the grid in place; return the flat grid indices it touched.

    The same cells as :func:`rasterize_scan`'s masks (each cell once; a hit wins over a free
    sample), the same float32 additions and clamping, but only on the observed cells.
    """
    state = np.zeros(wn * wn, dtype=np.uint8)  # 0 unseen, 1 free, 2 hit
    cap = min(wn * wn, cos.size * t.size + hx.size)
    order = np.empty(cap, dtype=np.int64)
    count = 0
    for i in range(cos.size):
        ci = cos[i]
        si = sin[i]
        lim = limit[i]
        for j in range(t.size):
            tj = t[j]
            if not tj < lim:
                break
            k = np.int64(np.int32(ly + si * tj)) * wn + np.int32(lx + ci * tj)
            if state[k] == 0:
                state[k] = 1
                order[count] = k
                count += 1
    for q in range(hx.size):
        k = np.int64(hy[q]) * wn + hx[q]
        if state[k] == 0:
            order[count] = k
            count += 1
        state[k] = 2
    rows, cols = logodds.shape
    out = np.empty(count, dtype=np.int64)
    n = 0
    for q in range(count):
        k = order[q]
        y = k // wn
        gr = wr0 + y
        gc = wc0 + (k - y * wn)
        if 0 <= gr < rows and 0 <= gc < cols:
            v = logodds[gr, gc] + (l_occ if state[k] == 2 else l_free)
            logodds[gr, gc] = min(max(v, lo_min), lo_max)
            out[n] = gr * cols + gc
            n += 1
    return out[:n]


class OccupancyMapper:
    """Builds an occupancy grid from successive laser scans.

    Args:
        config: mapping settings.
        bounds: (x0, y0, x1, y1) fixed map extent in metres; when None the grid starts around the
            first scan and grows as needed. Returns outside fixed bounds are ignored.
    """

    def __init__(
        self, config: MappingConfig | None = None, bounds: tuple[float, float, float, float] | None = None
    ) -> None:
        self.config = config or MappingConfig()
        c = self.config
        if c.resolution <= 0 or c.max_range <= 0 or not 0 < c.step <= 1.0:
            raise MappingError(
                f"need resolution > 0, max_range > 0 and 0 < step <= 1; got {c.resolution}, {c.max_range}, {c.step}"
            )
        if not (c.l_occ > 0 > c.l_free) or c.clamp[0] >= c.clamp[1]:
            raise MappingError(f"need l_occ > 0 > l_free and clamp[0] < clamp[1]; got {c.l_occ}, {c.l_free}, {c.clamp}")
        if bounds is not None and (bounds[2] <= bounds[0] or bounds[3] <= bounds[1]):
            raise MappingError(f"bounds must be (x0, y0, x1, y1) with x1 > x0 and y1 > y0, got {bounds}")
        self._bounds = bounds
        self.reset()

    # -- state ----------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget everything (a new floor, or a map reset); the history starts afresh."""
        res = self.config.resolution
        if self._bounds is None:
            self._origin = (0.0, 0.0)
            shape = (0, 0)
        else:
            x0, y0, x1, y1 = self._bounds
            self._origin = (x0, y0)
            shape = (int(math.ceil((y1 - y0) / res)), int(math.ceil((x1 - x0) / res)))
        self._logodds = np.zeros(shape, dtype=np.float32)
        # The published values, kept up to date scan by scan: -1 never observed, else 0..100.
        self._data = np.full(shape, -1, dtype=np.int8)
        self._history = MapHistory(shape=shape)
        self._published = False  # whether a grid handed out shares self._data
        # Double buffering: the buffer published before, and the revision it holds; reused (brought
        # up to date box by box) once nobody holds it, so publishing never copies the whole map.
        self._spare: np.ndarray | None = None
        self._spare_revision = 0

    @property
    def origin(self) -> tuple[float, float]:
        """Map-frame (x, y) of the lower-left corner of cell (0, 0), metres."""
        return self._origin

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols) of the current grid."""
        return (int(self._logodds.shape[0]), int(self._logodds.shape[1]))

    @property
    def history(self) -> MapHistory:
        """The change history of the current map (replaced on :meth:`reset`)."""
        return self._history

    @property
    def logodds(self) -> np.ndarray:
        """Read-only view of the log-odds grid (same indexing as the published data)."""
        view = self._logodds.view()
        view.flags.writeable = False
        return view

    # -- integration ----------------------------------------------------------------------
    def integrate(self, scan: LaserScan, pose: Pose2D | None = None) -> Box | None:
        """Fuse one scan into the cells of its window.

        Args:
            scan: the lidar scan; angles relative to the robot heading, ranges in metres.
            pose: map-frame pose the scan was taken at; ``scan.pose`` when None (a SLAM front end
                passes its corrected estimate here).

        Returns:
            The box of cells whose published value changed (grid coordinates after any growth),
            or None when none did.

        Raises:
            MappingError: on a malformed scan.
        """
        cfg = self.config
        pose = scan.pose if pose is None else pose
        if np.asarray(scan.ranges).size == 0:
            return None
        reach = min(scan.range_max, cfg.max_range)
        if self._bounds is None and scan.range_max > 0:
            self._ensure_covers(pose.x - reach, pose.y - reach, pose.x + reach, pose.y + reach)
        geo = _scan_geometry(scan, pose, self._origin, cfg)
        if geo is None:
            return None
        rows, cols = self.shape
        if rows == 0 or cols == 0:
            return None
        touched = _fuse_scan(
            self._logodds,
            *geo,
            np.float32(cfg.l_free),
            np.float32(cfg.l_occ),
            np.float32(cfg.clamp[0]),
            np.float32(cfg.clamp[1]),
        )
        if touched.size == 0:
            return None
        # Probability conversion only on the cells this scan observed.
        values = occupancy_values(self._logodds.reshape(-1)[touched])
        changed = values != self._data.reshape(-1)[touched]
        if not changed.any():
            return None
        touched = touched[changed]
        self._writable_data().reshape(-1)[touched] = values[changed]
        tr, tc = np.divmod(touched, cols)
        box = (int(tr.min()), int(tr.max()) + 1, int(tc.min()), int(tc.max()) + 1)
        self._history.record("box", box)
        return box

    def _writable_data(self) -> np.ndarray:
        """The data array, made private first if the last published grid shares it (copy on write).

        The spare buffer is reused when no grid, array or view of it is alive any more (its
        reference count says so): only the boxes changed since it was current are copied.
        Otherwise the data is copied whole.
        """
        if not self._published:
            return self._data
        # Held only by self._spare (and the call's argument): no grid or view of it is alive.
        free = self._spare is not None and sys.getrefcount(self._spare) == 2
        front = self._data
        spare = self._spare
        events = None
        if free and spare is not None and spare.shape == front.shape:
            events = self._history.since(self._spare_revision, self._history.revision)
        if events is not None and spare is not None:
            for r0, r1, c0, c1 in merge_boxes([p for kind, p in events if kind == "box"]):
                spare[r0:r1, c0:c1] = front[r0:r1, c0:c1]
            self._data = spare
        else:
            self._data = front.copy()
        self._spare, self._spare_revision = front, self._history.revision
        self._published = False
        return self._data

    def _ensure_covers(self, x0: float, y0: float, x1: float, y1: float) -> None:
        """Grow the (unbounded) grid so it covers the rectangle, keeping cells aligned."""
        res = self.config.resolution
        margin = self.config.grow_margin
        rows, cols = self.shape
        ox, oy = self._origin
        if rows and cols:
            if x0 >= ox and y0 >= oy and x1 <= ox + cols * res and y1 <= oy + rows * res:
                return
            cur = (ox, oy, ox + cols * res, oy + rows * res)
        else:
            cur = None
        nx0, ny0, nx1, ny1 = x0 - margin, y0 - margin, x1 + margin, y1 + margin
        if cur is not None:
            nx0, ny0 = min(nx0, cur[0]), min(ny0, cur[1])
            nx1, ny1 = max(nx1, cur[2]), max(ny1, cur[3])
        # Snap the new origin to a whole number of cells from the old one (or from 0).
        base_x, base_y = (ox, oy) if cur is not None else (0.0, 0.0)
        nox = base_x + math.floor((nx0 - base_x) / res) * res
        noy = base_y + math.floor((ny0 - base_y) / res) * res
        ncols = int(math.ceil((nx1 - nox) / res - 1e-9))
        nrows = int(math.ceil((ny1 - noy) / res - 1e-9))
        lo = np.zeros((nrows, ncols), dtype=np.float32)
        data = np.full((nrows, ncols), -1, dtype=np.int8)
        dr = dc = 0
        if cur is not None:
            dr = int(round((oy - noy) / res))
            dc = int(round((ox - nox) / res))
            lo[dr : dr + rows, dc : dc + cols] = self._logodds
            data[dr : dr + rows, dc : dc + cols] = self._data
        self._logodds, self._data, self._origin = lo, data, (nox, noy)
        self._published, self._spare = False, None  # the new array is not shared
        # The new cells are unknown; consumers recompute around them (their old border cells too).
        self._history.record("shift", (dr, dc, nrows, ncols))
        for box in _new_strips(dr, dc, rows, cols, nrows, ncols):
            self._history.record("box", box)

    # -- output ---------------------------------------------------------------------------
    def grid(self, stamp: float = 0.0) -> MapGrid:
        """The map as an occupancy grid (no computation: the values are kept up to date per scan).

        Args:
            stamp: robot-clock seconds to stamp it with.

        Returns:
            A :class:`MapGrid` with read-only int8 data: -1 never observed, else
            round(100 * P(occupied)); it shares memory with the mapper until the next change.
        """
        if self._data.size == 0:
            data = np.full((1, 1), -1, dtype=np.int8)
            data.flags.writeable = False
            return MapGrid(data=data, resolution=self.config.resolution, origin=self._origin, stamp=stamp)
        view = self._data.view()
        view.flags.writeable = False
        grid = MapGrid(data=view, resolution=self.config.resolution, origin=self._origin, stamp=stamp)
        grid.history = self._history
        grid.revision = self._history.revision
        self._published = True
        return grid

    def explored_area(self) -> float:
        """Square metres of known-free space."""
        # Same rule as grid(): rounded percentage below FREE_THRESHOLD.
        free = (self._data >= 0) & (self._data < OccupancyGrid.FREE_THRESHOLD)
        return float(free.sum()) * self.config.resolution**2


def _new_strips(dr: int, dc: int, rows: int, cols: int, nrows: int, ncols: int) -> list[Box]:
    """Boxes covering the cells of a grown grid that lie outside the old one."""
    if rows == 0 or cols == 0:
        return [(0, nrows, 0, ncols)]
    strips = [
        (0, dr, 0, ncols),
        (dr + rows, nrows, 0, ncols),
        (dr, dr + rows, 0, dc),
        (dr, dr + rows, dc + cols, ncols),
    ]
    return [b for b in strips if b[1] > b[0] and b[3] > b[2]]
