"""Scans recorded from a real pybullet run, shared by the incremental-map equivalence tests.

The small world is explored with the project's own closest-frontier explorer (lidar only, seeded,
so the run is the same every time); every scan the robot's mapper integrates is recorded with its
pose. Recording once per test process keeps the three test modules cheap.
"""

from __future__ import annotations

import functools
import tempfile
from dataclasses import dataclass
from unittest import mock

from reasonnav.types import LaserScan


@dataclass(frozen=True)
class Recording:
    """Scans in the order the robot integrated them (each carries its pose)."""

    scans: tuple[LaserScan, ...]


@functools.lru_cache(maxsize=4)
def recorded_run(world: str = "small", seconds: float = 90.0, seed: int = 0) -> Recording:
    """Explore ``world`` for ``seconds`` simulated seconds and return every integrated scan."""
    from reasonnav.explore import ExploreConfig, run_explore
    from reasonnav.navigation.mapping import OccupancyMapper

    scans: list[LaserScan] = []
    real = OccupancyMapper.integrate

    def recording(self: OccupancyMapper, scan: LaserScan, pose: object = None) -> object:
        scans.append(scan)
        return real(self, scan, pose)

    with tempfile.TemporaryDirectory() as out, mock.patch.object(OccupancyMapper, "integrate", recording):
        run_explore(ExploreConfig(world=world, time_limit=seconds, out_dir=out, camera=False, seed=seed))
    return Recording(scans=tuple(scans))
