"""Scans recorded from a real pybullet run, shared by the incremental-map equivalence tests.

The small world is explored with the project's own closest-frontier explorer (lidar only, seeded,
so the run is the same every time); every scan the robot's mapper integrates is recorded with its
pose. Recording once per test process keeps the three test modules cheap.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

from reasonnav.types import LaserScan


@dataclass(frozen=True)
class Recording:
    """Scans in the order the robot integrated them (each carries its pose)."""

    scans: tuple[LaserScan, ...]


@functools.lru_cache(maxsize=4)
def recorded_run(world: str = "small", seconds: float = 90.0, seed: int = 0) -> Recording:
    """Explore ``world`` for ``seconds`` simulated seconds and return every integrated scan."""
    from reasonnav.navigation.bench import record_scans

    return Recording(scans=tuple(record_scans(world, seconds, seed)))
