"""Log-odds occupancy mapping from 2D lidar scans (the mapping half of slam_toolbox).

The robot's pose is taken as given (the simulator's localisation, or a SLAM estimate on a real
robot). Each scan is integrated in one vectorised pass: every ray is sampled at sub-cell spacing
from the scan pose; cells along the ray get ``l_free``, the cell of the return gets ``l_occ``, each
cell at most once per scan (an occupied observation wins over a free one in the same scan), and
log-odds are clamped. Rays with no return (inf, or beyond ``range_max``) clear free space up to
``min(range_max, max_range)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from reasonnav.types import LaserScan, OccupancyGrid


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
        """Forget everything (a new floor, or a map reset)."""
        res = self.config.resolution
        if self._bounds is None:
            self._origin = (0.0, 0.0)
            self._logodds = np.zeros((0, 0), dtype=np.float32)
            self._seen = np.zeros((0, 0), dtype=bool)
        else:
            x0, y0, x1, y1 = self._bounds
            self._origin = (x0, y0)
            shape = (int(math.ceil((y1 - y0) / res)), int(math.ceil((x1 - x0) / res)))
            self._logodds = np.zeros(shape, dtype=np.float32)
            self._seen = np.zeros(shape, dtype=bool)

    @property
    def origin(self) -> tuple[float, float]:
        """Map-frame (x, y) of the lower-left corner of cell (0, 0), metres."""
        return self._origin

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols) of the current grid."""
        return (int(self._logodds.shape[0]), int(self._logodds.shape[1]))

    # -- integration ----------------------------------------------------------------------
    def integrate(self, scan: LaserScan) -> None:
        """Fuse one scan taken at ``scan.pose``.

        Args:
            scan: the lidar scan; angles relative to the robot heading, ranges in metres.

        Raises:
            MappingError: on a malformed scan.
        """
        cfg = self.config
        res = cfg.resolution
        ranges = np.asarray(scan.ranges, dtype=np.float64).reshape(-1)
        if ranges.size == 0:
            return
        if scan.range_max <= 0 or not math.isfinite(scan.angle_increment):
            raise MappingError(f"scan needs range_max > 0 and a finite angle_increment, got {scan.range_max}")
        reach = min(scan.range_max, cfg.max_range)
        ranges = np.where(np.isnan(ranges), np.inf, ranges)
        hit = np.isfinite(ranges) & (ranges < reach) & (ranges >= 0)
        length = np.where(hit, ranges, reach)

        px, py, yaw = scan.pose.x, scan.pose.y, scan.pose.yaw
        ang = yaw + scan.angle_min + scan.angle_increment * np.arange(ranges.size)
        cos, sin = np.cos(ang), np.sin(ang)
        if self._bounds is None:
            self._ensure_covers(px - reach, py - reach, px + reach, py + reach)
        ox, oy = self._origin
        rows, cols = self.shape

        # A local window covering the whole scan reach, in cell units; clipped to the grid at the end.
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
        fx = (lx + np.outer(cos32, t)).astype(np.int32)  # window coords are >= 0, so int() is floor
        fy = (ly + np.outer(sin32, t)).astype(np.int32)
        mask = t[None, :] < (length / res - 0.5 * dt).astype(np.float32)[:, None]
        free_m = np.zeros((wn, wn), dtype=bool)
        free_m.reshape(-1)[(fy * wn + fx)[mask]] = True

        # Hit cells: a little past the return point, inside the surface.
        hl = (length[hit] / res + cfg.hit_depth).astype(np.float32)
        hx = (lx + hl * cos32[hit]).astype(np.int32)
        hy = (ly + hl * sin32[hit]).astype(np.int32)
        hit_m = np.zeros((wn, wn), dtype=bool)
        hit_m[hy, hx] = True
        free_m &= ~hit_m

        # Clip the window to the grid.
        r0, c0 = max(0, wr0), max(0, wc0)
        r1, c1 = min(rows, wr0 + wn), min(cols, wc0 + wn)
        if r1 <= r0 or c1 <= c0:
            return
        win = (slice(r0, r1), slice(c0, c1))
        local = (slice(r0 - wr0, r1 - wr0), slice(c0 - wc0, c1 - wc0))
        free_m = free_m[local]
        hit_m = hit_m[local]
        lo = self._logodds[win]
        lo[free_m] += np.float32(cfg.l_free)
        lo[hit_m] += np.float32(cfg.l_occ)
        np.clip(lo, cfg.clamp[0], cfg.clamp[1], out=lo)
        self._seen[win] |= free_m | hit_m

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
        seen = np.zeros((nrows, ncols), dtype=bool)
        if cur is not None:
            dr = int(round((oy - noy) / res))
            dc = int(round((ox - nox) / res))
            lo[dr : dr + rows, dc : dc + cols] = self._logodds
            seen[dr : dr + rows, dc : dc + cols] = self._seen
        self._logodds, self._seen, self._origin = lo, seen, (nox, noy)

    # -- output ---------------------------------------------------------------------------
    def grid(self, stamp: float = 0.0) -> OccupancyGrid:
        """The map as an occupancy grid.

        Args:
            stamp: robot-clock seconds to stamp it with.

        Returns:
            int8 data: -1 never observed, else round(100 * P(occupied)).
        """
        if self._logodds.size == 0:
            data = np.full((1, 1), -1, dtype=np.int8)
            return OccupancyGrid(data=data, resolution=self.config.resolution, origin=self._origin, stamp=stamp)
        prob = 1.0 / (1.0 + np.exp(-self._logodds))
        data = np.rint(prob * 100.0).astype(np.int8)
        data[~self._seen] = -1
        return OccupancyGrid(data=data, resolution=self.config.resolution, origin=self._origin, stamp=stamp)

    def explored_area(self) -> float:
        """Square metres of known-free space."""
        # Same rule as grid(): rounded percentage below FREE_THRESHOLD.
        free = self._seen & (self._logodds < _logit((OccupancyGrid.FREE_THRESHOLD - 0.5) / 100.0))
        return float(free.sum()) * self.config.resolution**2


def _logit(p: float) -> float:
    return math.log(p / (1.0 - p))
