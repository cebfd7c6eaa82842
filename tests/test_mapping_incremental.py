"""Windowed mapping against the whole-map mapper it replaced, cell for cell, on scans of a real run.

The reference below is the previous mapper (log-odds over the scan window, then ``exp`` over the whole
map for every published grid), kept verbatim as the specification. The incremental mapper converts
only the cells a scan observed; the published grids must be bit-identical after every scan, and the
history boxes must cover every cell whose value changed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from reasonnav.navigation.mapping import MapGrid, MappingConfig, OccupancyMapper, occupancy_values
from reasonnav.tests.recorded_run import recorded_run
from reasonnav.types import LaserScan, Pose2D


class WholeMapReference:
    """The previous OccupancyMapper: same integration, probabilities over the whole map per grid."""

    def __init__(self, config: MappingConfig) -> None:
        self.config = config
        self.origin = (0.0, 0.0)
        self.logodds = np.zeros((0, 0), dtype=np.float32)
        self.seen = np.zeros((0, 0), dtype=bool)

    def integrate(self, scan: LaserScan) -> None:
        cfg = self.config
        res = cfg.resolution
        ranges = np.asarray(scan.ranges, dtype=np.float64).reshape(-1)
        if ranges.size == 0:
            return
        reach = min(scan.range_max, cfg.max_range)
        ranges = np.where(np.isnan(ranges), np.inf, ranges)
        hit = np.isfinite(ranges) & (ranges < reach) & (ranges >= 0)
        length = np.where(hit, ranges, reach)
        px, py, yaw = scan.pose.x, scan.pose.y, scan.pose.yaw
        ang = yaw + scan.angle_min + scan.angle_increment * np.arange(ranges.size)
        cos, sin = np.cos(ang), np.sin(ang)
        self._ensure_covers(px - reach, py - reach, px + reach, py + reach)
        ox, oy = self.origin
        rows, cols = self.logodds.shape
        wr0 = int(math.floor((py - oy) / res - reach / res)) - 2
        wc0 = int(math.floor((px - ox) / res - reach / res)) - 2
        wn = int(math.ceil(2.0 * reach / res)) + 5
        lx = np.float32((px - ox) / res - wc0)
        ly = np.float32((py - oy) / res - wr0)
        dt = cfg.step
        n_steps = int(math.ceil(float(length.max()) / res / dt)) + 1
        t = np.arange(n_steps, dtype=np.float32) * np.float32(dt)
        cos32, sin32 = cos.astype(np.float32), sin.astype(np.float32)
        fx = (lx + np.outer(cos32, t)).astype(np.int32)
        fy = (ly + np.outer(sin32, t)).astype(np.int32)
        mask = t[None, :] < (length / res - 0.5 * dt).astype(np.float32)[:, None]
        free_m = np.zeros((wn, wn), dtype=bool)
        free_m.reshape(-1)[(fy * wn + fx)[mask]] = True
        hl = (length[hit] / res + cfg.hit_depth).astype(np.float32)
        hx = (lx + hl * cos32[hit]).astype(np.int32)
        hy = (ly + hl * sin32[hit]).astype(np.int32)
        hit_m = np.zeros((wn, wn), dtype=bool)
        hit_m[hy, hx] = True
        free_m &= ~hit_m
        r0, c0 = max(0, wr0), max(0, wc0)
        r1, c1 = min(rows, wr0 + wn), min(cols, wc0 + wn)
        win = (slice(r0, r1), slice(c0, c1))
        local = (slice(r0 - wr0, r1 - wr0), slice(c0 - wc0, c1 - wc0))
        lo = self.logodds[win]
        lo[free_m[local]] += np.float32(cfg.l_free)
        lo[hit_m[local]] += np.float32(cfg.l_occ)
        np.clip(lo, cfg.clamp[0], cfg.clamp[1], out=lo)
        self.seen[win] |= free_m[local] | hit_m[local]

    def _ensure_covers(self, x0: float, y0: float, x1: float, y1: float) -> None:
        res, margin = self.config.resolution, self.config.grow_margin
        rows, cols = self.logodds.shape
        ox, oy = self.origin
        cur = None
        if rows and cols:
            if x0 >= ox and y0 >= oy and x1 <= ox + cols * res and y1 <= oy + rows * res:
                return
            cur = (ox, oy, ox + cols * res, oy + rows * res)
        nx0, ny0, nx1, ny1 = x0 - margin, y0 - margin, x1 + margin, y1 + margin
        if cur is not None:
            nx0, ny0 = min(nx0, cur[0]), min(ny0, cur[1])
            nx1, ny1 = max(nx1, cur[2]), max(ny1, cur[3])
        base_x, base_y = (ox, oy) if cur is not None else (0.0, 0.0)
        nox = base_x + math.floor((nx0 - base_x) / res) * res
        noy = base_y + math.floor((ny0 - base_y) / res) * res
        ncols = int(math.ceil((nx1 - nox) / res - 1e-9))
        nrows = int(math.ceil((ny1 - noy) / res - 1e-9))
        lo = np.zeros((nrows, ncols), dtype=np.float32)
        seen = np.zeros((nrows, ncols), dtype=bool)
        if cur is not None:
            dr, dc = int(round((oy - noy) / res)), int(round((ox - nox) / res))
            lo[dr : dr + rows, dc : dc + cols] = self.logodds
            seen[dr : dr + rows, dc : dc + cols] = self.seen
        self.logodds, self.seen, self.origin = lo, seen, (nox, noy)

    def grid_data(self) -> np.ndarray:
        prob = 1.0 / (1.0 + np.exp(-self.logodds))
        data = np.rint(prob * 100.0).astype(np.int8)
        data[~self.seen] = -1
        return data


def test_windowed_mapper_matches_whole_map_reference_after_every_scan() -> None:
    scans = recorded_run().scans
    assert len(scans) > 500
    cfg = MappingConfig(max_range=12.0)
    mapper, ref = OccupancyMapper(cfg), WholeMapReference(cfg)
    previous: MapGrid | None = None
    grew = 0
    for i, scan in enumerate(scans):
        shape = mapper.shape
        box = mapper.integrate(scan)
        ref.integrate(scan)
        grew += mapper.shape != shape
        grid = mapper.grid(stamp=scan.stamp)
        assert grid.origin == ref.origin and grid.shape == ref.logodds.shape
        expected = ref.grid_data()
        assert np.array_equal(grid.data, expected), f"scan {i}: {(grid.data != expected).sum()} cells differ"
        np.testing.assert_array_equal(mapper.logodds, ref.logodds)
        if previous is not None and mapper.shape == shape:
            diff = np.argwhere(previous.data != grid.data)
            if len(diff):
                assert box is not None
                assert (diff[:, 0] >= box[0]).all() and (diff[:, 0] < box[1]).all()
                assert (diff[:, 1] >= box[2]).all() and (diff[:, 1] < box[3]).all()
            else:
                assert box is None
        previous = grid
    assert grew >= 2, "the recorded run should make the map grow"
    free = ((expected >= 0) & (expected < 25)).sum()
    assert mapper.explored_area() == pytest.approx(free * cfg.resolution**2)


def test_published_grid_is_a_read_only_snapshot() -> None:
    scans = recorded_run().scans
    mapper = OccupancyMapper(MappingConfig())
    mapper.integrate(scans[0])
    first = mapper.grid()
    kept = first.data.copy()
    with pytest.raises(ValueError):
        first.data[0, 0] = 5
    for scan in scans[1:200]:
        mapper.integrate(scan)
    # Later scans never write into a grid that was handed out.
    assert np.array_equal(first.data, kept)
    later = mapper.grid()
    assert later.revision > first.revision and later.history is first.history
    events = later.history.since(first.revision, later.revision)
    assert events and {kind for kind, _ in events} <= {"box", "shift"}
    mapper.reset()
    assert mapper.grid().history is not first.history


def test_occupancy_values_and_integrate_at_an_explicit_pose() -> None:
    lo = np.array([-4.0, -0.4, 0.0, 0.85, 4.0], dtype=np.float32)
    assert occupancy_values(lo).tolist() == [2, 40, 50, 70, 98]
    # A scan integrated at an explicit pose equals the same scan carrying that pose (the SLAM hook).
    scan = recorded_run().scans[10]
    moved = Pose2D(scan.pose.x + 0.5, scan.pose.y - 0.25, scan.pose.yaw + 0.1)
    a, b = OccupancyMapper(), OccupancyMapper()
    a.integrate(scan, pose=moved)
    b.integrate(LaserScan(scan.angle_min, scan.angle_increment, scan.ranges, scan.range_max, moved, scan.stamp))
    assert np.array_equal(a.grid().data, b.grid().data) and a.origin == b.origin


def test_double_buffered_publishing_matches_reference() -> None:
    # The robot keeps only its latest grid, so the mapper reuses the buffer published before it,
    # bringing it up to date box by box; the grids must still be exact, and old grids unchanged.
    scans = recorded_run().scans
    cfg = MappingConfig()
    mapper, ref = OccupancyMapper(cfg), WholeMapReference(cfg)
    buffers = set()
    held = None
    for i, scan in enumerate(scans):
        mapper.integrate(scan)
        ref.integrate(scan)
        if i % 5 == 4:
            held = mapper.grid()  # the previous grid is dropped here, as SimRobot.occupancy does
            buffers.add(id(held.data.base))
            assert np.array_equal(held.data, ref.grid_data()), f"scan {i}"
    assert held is not None
    kept = held.data.copy()
    for scan in scans[:50]:
        mapper.integrate(scan)
    assert np.array_equal(held.data, kept)
    # Two buffers in turn, plus one new buffer each time the map grew.
    assert len(buffers) < 20


def test_history_since_returns_the_newest_events_in_order_and_none_when_dropped() -> None:
    from reasonnav.navigation.mapping import MapHistory

    h = MapHistory(limit=5)
    for i in range(8):
        h.record("box", (i, i + 1, 0, 1))
    assert h.since(8, 8) == []
    assert h.since(5, 8) == [("box", (5, 6, 0, 1)), ("box", (6, 7, 0, 1)), ("box", (7, 8, 0, 1))]
    assert h.since(4, 6) == [("box", (4, 5, 0, 1)), ("box", (5, 6, 0, 1))]
    assert h.since(2, 8) is None  # revision 3 was dropped (only the last 5 kept)
    assert h.since(6, 5) is None
