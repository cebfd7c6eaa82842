"""Log-odds mapping from synthetic ray-cast scans over a hand-made world."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reasonnav.navigation.mapping import MappingConfig, MappingError, OccupancyMapper
from reasonnav.types import LaserScan, Pose2D

RES = 0.05


def _world() -> np.ndarray:
    """True occupancy, 8 m x 6 m at 5 cm, origin (0, 0): outer walls, a partition with a door, a pillar."""
    occ = np.zeros((120, 160), dtype=bool)
    occ[:2, :] = occ[-2:, :] = True
    occ[:, :2] = occ[:, -2:] = True
    occ[:, 80:82] = True
    occ[50:70, 80:82] = False  # 1 m doorway
    occ[20:30, 30:40] = True  # pillar
    return occ


def _cast(occ: np.ndarray, pose: Pose2D, n: int = 360, range_max: float = 6.0) -> LaserScan:
    """Exact DDA ray casting on the true grid (independent of the mapper's sampling)."""
    ranges = np.full(n, np.inf, dtype=np.float32)
    inc = 2 * math.pi / n
    for i in range(n):
        a = pose.yaw - math.pi + i * inc
        dx, dy = math.cos(a), math.sin(a)
        x, y = pose.x / RES, pose.y / RES
        cx, cy = int(math.floor(x)), int(math.floor(y))
        step_x, step_y = (1 if dx > 0 else -1), (1 if dy > 0 else -1)
        t_max_x = ((cx + (dx > 0)) - x) / dx if dx != 0 else math.inf
        t_max_y = ((cy + (dy > 0)) - y) / dy if dy != 0 else math.inf
        t_dx = abs(1 / dx) if dx != 0 else math.inf
        t_dy = abs(1 / dy) if dy != 0 else math.inf
        t = 0.0
        while t * RES < range_max:
            if t_max_x < t_max_y:
                t = t_max_x
                t_max_x += t_dx
                cx += step_x
            else:
                t = t_max_y
                t_max_y += t_dy
                cy += step_y
            if not (0 <= cy < occ.shape[0] and 0 <= cx < occ.shape[1]):
                break
            if occ[cy, cx]:
                if t * RES < range_max:
                    ranges[i] = t * RES
                break
    return LaserScan(angle_min=-math.pi, angle_increment=inc, ranges=ranges, range_max=range_max, pose=pose, stamp=0.0)


def test_driving_through_world_recovers_free_space_and_walls() -> None:
    occ = _world()
    mapper = OccupancyMapper(MappingConfig(resolution=RES))
    route = [(1.0, 1.0), (3.0, 1.0), (3.0, 4.5), (1.2, 4.5), (3.5, 3.0), (5.0, 3.0), (7.0, 1.5), (7.0, 4.8)]
    poses = []
    for (x0, y0), (x1, y1) in zip(route[:-1], route[1:], strict=True):
        for f in np.linspace(0, 1, 8, endpoint=False):
            poses.append(Pose2D(x0 + f * (x1 - x0), y0 + f * (y1 - y0), 0.3 * len(poses)))
    for pose in poses:
        mapper.integrate(_cast(occ, pose))
    grid = mapper.grid(stamp=1.0)
    assert grid.stamp == 1.0
    # Resample the mapper's grid onto the true grid's cells.
    rr, cc = np.mgrid[0 : occ.shape[0], 0 : occ.shape[1]]
    mr, mc = grid.world_to_cell(0.0, 0.0)
    data = grid.data[rr + mr, cc + mc]
    est_free = (data >= 0) & (data < 25)
    est_occ = data >= 65
    # "Visited area": cells a ray could have reached (the whole interior here: all rooms driven).
    true_free = ~occ
    inter = (est_free & true_free).sum()
    union = (est_free | true_free).sum()
    assert inter / union >= 0.9
    assert not (est_free & occ).any(), "a true wall cell was marked free"
    # Most wall faces seen from inside are marked occupied; nothing inside the free space is.
    assert (est_occ & true_free).sum() == 0
    assert est_occ.sum() > 500
    assert mapper.explored_area() == pytest.approx(est_free.sum() * RES * RES, rel=0.01)


def test_inf_returns_clear_to_range_max_and_grid_grows() -> None:
    mapper = OccupancyMapper(MappingConfig(resolution=0.1, max_range=10.0))
    ranges = np.full(90, np.inf, dtype=np.float32)
    for k in range(3):
        mapper.integrate(
            LaserScan(
                angle_min=-math.pi,
                angle_increment=2 * math.pi / 90,
                ranges=ranges,
                range_max=4.0,
                pose=Pose2D(0.0, 0.0, 0.0),
                stamp=float(k),
            )
        )
    grid = mapper.grid()
    assert (grid.data == 100).sum() == 0
    assert grid.data[grid.world_to_cell(3.5, 0.0)] < 25  # cleared out to range_max
    assert grid.data[grid.world_to_cell(4.6, 0.0)] == -1
    shape0 = mapper.shape
    mapper.integrate(
        LaserScan(
            angle_min=-math.pi,
            angle_increment=2 * math.pi / 90,
            ranges=ranges,
            range_max=4.0,
            pose=Pose2D(30.0, -20.0, 0.0),
            stamp=5.0,
        )
    )
    assert mapper.shape[0] > shape0[0] and mapper.shape[1] > shape0[1]
    grid2 = mapper.grid()
    # Old cells kept their values and alignment after growing.
    assert grid2.data[grid2.world_to_cell(3.5, 0.0)] == grid.data[grid.world_to_cell(3.5, 0.0)]
    assert grid2.data[grid2.world_to_cell(30.0, -21.0)] >= 0


def test_fixed_bounds_and_reset() -> None:
    mapper = OccupancyMapper(MappingConfig(resolution=0.1), bounds=(-2.0, -2.0, 2.0, 2.0))
    ranges = np.full(36, 1.0, dtype=np.float32)
    scan = LaserScan(
        angle_min=0.0,
        angle_increment=2 * math.pi / 36,
        ranges=ranges,
        range_max=5.0,
        pose=Pose2D(1.5, 0.0, 0.0),
        stamp=0.0,
    )
    mapper.integrate(scan)
    grid = mapper.grid()
    assert grid.shape == (40, 40) and grid.origin == (-2.0, -2.0)
    assert (grid.data >= 65).sum() > 0
    mapper.reset()
    assert (mapper.grid().data == -1).all()
    assert mapper.explored_area() == 0.0


def test_bad_config() -> None:
    with pytest.raises(MappingError, match="resolution"):
        OccupancyMapper(MappingConfig(resolution=0.0))
    with pytest.raises(MappingError, match="bounds"):
        OccupancyMapper(bounds=(1.0, 0.0, 0.0, 1.0))
