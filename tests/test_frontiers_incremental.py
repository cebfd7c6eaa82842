"""Incremental frontier extraction against the whole-map version, on the grids of a recorded run.

The reference is the previous whole-map implementation, kept verbatim. Frontiers must come out in
the same order with identical points, sizes and midpoints.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from reasonnav.navigation.mapping import MappingConfig, OccupancyMapper
from reasonnav.perception.frontiers import Frontier, _arc_midpoint, _runs, _seed_cell, extract_frontiers, frontier_stats
from reasonnav.tests.recorded_run import recorded_run
from reasonnav.types import OccupancyGrid


def reference_frontiers(
    grid: OccupancyGrid, robot_xy: tuple[float, float], robot_radius: float = 0.3, min_size: float = 0.5
) -> list[Frontier]:
    """The previous extract_frontiers: masks, flood fill and contours over the whole map."""
    res = grid.resolution
    data = np.pad(grid.data, 1, constant_values=-1)
    free = ((data >= 0) & (data < OccupancyGrid.FREE_THRESHOLD)).astype(np.uint8)
    occ = (data >= OccupancyGrid.OCCUPIED_THRESHOLD).astype(np.uint8)
    unknown = ((free == 0) & (occ == 0)).astype(np.uint8)
    rad = int(math.ceil(robot_radius / res))
    if rad > 0:
        disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * rad + 1, 2 * rad + 1))
        occ_dil = cv2.dilate(occ, disk)
    else:
        occ_dil = occ
    navigable = free & (1 - occ_dil)
    seed = _seed_cell(navigable, grid, robot_xy, rad + 2)
    if seed is None:
        return []
    h, w = navigable.shape
    ff_mask = np.zeros((h + 2, w + 2), dtype=np.uint8)
    cv2.floodFill(navigable, ff_mask, (seed[1], seed[0]), 2, flags=8)
    region = (navigable == 2).astype(np.uint8)
    open_unknown = unknown & (1 - occ_dil)
    touches = cv2.dilate(open_unknown, np.ones((3, 3), np.uint8)).astype(bool)
    contours, _ = cv2.findContours(region, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    frontiers: list[Frontier] = []
    for contour in contours:
        pts = contour.reshape(-1, 2)
        if len(pts) < 2:
            continue
        flags = touches[pts[:, 1], pts[:, 0]]
        for seg in _runs(pts, flags):
            xy = np.column_stack(
                (grid.origin[0] + (seg[:, 0] - 1 + 0.5) * res, grid.origin[1] + (seg[:, 1] - 1 + 0.5) * res)
            )
            steps = np.hypot(*np.diff(xy, axis=0).T) if len(xy) > 1 else np.zeros(0)
            size = float(steps.sum()) + res
            if size < min_size:
                continue
            frontiers.append(Frontier(midpoint=_arc_midpoint(xy, steps), size=size, points=xy))
    frontiers.sort(key=lambda f: -f.size)
    return frontiers


def _same(got: list[Frontier], want: list[Frontier]) -> bool:
    return len(got) == len(want) and all(
        g.midpoint == w.midpoint and g.size == w.size and np.array_equal(g.points, w.points)
        for g, w in zip(got, want, strict=True)
    )


def test_incremental_frontiers_match_whole_map_on_a_recorded_run() -> None:
    scans = recorded_run().scans
    mapper = OccupancyMapper(MappingConfig(max_range=12.0))
    before = frontier_stats()
    checked = nonempty = 0
    for i, scan in enumerate(scans):
        mapper.integrate(scan)
        if i % 10 and not 200 <= i < 215:  # the stream refreshes at 1 Hz; some single-scan steps too
            continue
        grid = mapper.grid(stamp=scan.stamp)
        xy = (scan.pose.x, scan.pose.y)
        want = reference_frontiers(grid, xy)
        got = extract_frontiers(grid, xy)
        assert _same(got, want), f"scan {i}: {len(got)} vs {len(want)} frontiers"
        plain = OccupancyGrid(data=np.array(grid.data), resolution=grid.resolution, origin=grid.origin)
        assert _same(extract_frontiers(plain, xy), want)  # the whole-map path is unchanged too
        # Same map, robot elsewhere in its region (or outside it): still the same as the reference.
        for dx, dy in ((0.6, 0.0), (0.0, -0.6), (25.0, 25.0)):
            moved = (xy[0] + dx, xy[1] + dy)
            assert _same(extract_frontiers(grid, moved), reference_frontiers(grid, moved)), f"scan {i}, {moved}"
        checked += 1
        nonempty += bool(want)
    after = frontier_stats()
    assert checked > 90 and nonempty > 50
    assert after["full"] - before["full"] == 0  # even the first grid starts from revision 0
    assert after["incremental"] - before["incremental"] == checked
    assert after["reused"] > before["reused"]


def test_min_size_and_robot_radius_are_honoured_incrementally() -> None:
    scans = recorded_run().scans
    mapper = OccupancyMapper()
    for scan in scans[:300]:
        mapper.integrate(scan)
    grid = mapper.grid()
    xy = (scans[299].pose.x, scans[299].pose.y)
    for radius, min_size in ((0.3, 0.5), (0.3, 0.1), (0.2, 0.5), (0.0, 0.5)):
        assert _same(extract_frontiers(grid, xy, radius, min_size), reference_frontiers(grid, xy, radius, min_size))
