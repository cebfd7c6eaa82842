"""Incremental inflation against whole-map inflation, cell for cell, on the grids of a recorded run."""

from __future__ import annotations

import numpy as np
import pytest

from reasonnav.navigation.costmap import inflate, inflation_stats
from reasonnav.navigation.mapping import MappingConfig, OccupancyMapper
from reasonnav.tests.recorded_run import recorded_run
from reasonnav.types import OccupancyGrid


def _plain(grid: OccupancyGrid) -> OccupancyGrid:
    """The same grid without its mapper history: inflated over the whole map."""
    return OccupancyGrid(data=np.array(grid.data), resolution=grid.resolution, origin=grid.origin)


@pytest.mark.parametrize(
    ("robot_radius", "inflation_radius", "cost_scaling"),
    [(0.3, 0.8, 3.0), (0.3, 0.3, 0.0)],  # the planner's costmap and the navigator's block check
)
def test_incremental_inflation_is_bit_identical_to_whole_map(
    robot_radius: float, inflation_radius: float, cost_scaling: float
) -> None:
    scans = recorded_run().scans
    mapper = OccupancyMapper(MappingConfig(max_range=12.0))
    before = inflation_stats()
    checked = 0
    for i, scan in enumerate(scans):
        mapper.integrate(scan)
        # Replans come at 1 Hz (every 10 scans); check some single-scan steps too.
        if i % 10 and not 100 <= i < 120:
            continue
        grid = mapper.grid(stamp=scan.stamp)
        got = inflate(grid, robot_radius, inflation_radius, cost_scaling)
        want = inflate(_plain(grid), robot_radius, inflation_radius, cost_scaling)
        assert got.shape == want.shape
        assert np.array_equal(got, want), f"scan {i}: {(got != want).sum()} cells differ"
        assert inflate(grid, robot_radius, inflation_radius, cost_scaling) is got  # same revision: reused
        checked += 1
    after = inflation_stats()
    assert checked > 90
    # Even the first grid is built from revision 0 (all unknown) and the boxes changed since.
    assert after["full"] - before["full"] == 0, "no grid should be inflated whole"
    assert after["incremental"] - before["incremental"] == checked
    assert after["reused"] - before["reused"] >= checked


def test_costmap_of_a_mapper_grid_is_read_only_and_stays_valid() -> None:
    scans = recorded_run().scans
    mapper = OccupancyMapper()
    for scan in scans[:50]:
        mapper.integrate(scan)
    grid = mapper.grid()
    costs = inflate(grid)
    kept = costs.copy()
    with pytest.raises(ValueError):
        costs[0, 0] = 0
    for scan in scans[50:150]:
        mapper.integrate(scan)
    newer = inflate(mapper.grid())
    assert np.array_equal(costs, kept), "a handed-out costmap never changes"
    assert np.array_equal(newer, inflate(_plain(mapper.grid())))
    # An older grid asked after a newer one is still right (inflated whole, the cache kept).
    assert np.array_equal(inflate(grid), kept)
