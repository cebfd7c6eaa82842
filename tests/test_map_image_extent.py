"""The decision picture's view: extent of the known map and the point mapper."""

from __future__ import annotations

import numpy as np

from reasonnav.perception.landmarks import FRONTIER, Landmark, Snapshot
from reasonnav.perception.map_image import _extent_points, image_mapper, world_to_image
from reasonnav.types import OccupancyGrid, Pose2D


def _argwhere_extent(grid: OccupancyGrid) -> tuple[int, int, int, int]:
    known = np.argwhere(grid.data >= 0)
    (r0, c0), (r1, c1) = known.min(axis=0), known.max(axis=0)
    return int(r0), int(c0), int(r1), int(c1)


def test_extent_is_the_known_cells_bounding_box() -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        data = np.full((int(rng.integers(5, 80)), int(rng.integers(5, 80))), -1, np.int8)
        r0, c0 = int(rng.integers(0, data.shape[0])), int(rng.integers(0, data.shape[1]))
        r1, c1 = int(rng.integers(r0, data.shape[0])), int(rng.integers(c0, data.shape[1]))
        data[r0, c0] = data[r1, c1] = 0
        data[rng.integers(r0, r1 + 1, 10), rng.integers(c0, c1 + 1, 10)] = 100
        grid = OccupancyGrid(data=data, resolution=0.1, origin=(-2.0, 3.0))
        snap = Snapshot([], robot=Pose2D(-1.0, 4.0))
        a0, b0, a1, b1 = _argwhere_extent(grid)
        assert (a0, b0, a1, b1) == (r0, c0, r1, c1)
        pts = _extent_points(grid, snap, None)
        ox, oy = grid.origin
        lo = np.minimum([-1.0, 4.0], [ox + c0 * 0.1, oy + r0 * 0.1]) - 1.5
        hi = np.maximum([-1.0, 4.0], [ox + (c1 + 1) * 0.1, oy + (r1 + 1) * 0.1]) + 1.5
        assert np.allclose(pts.min(axis=0), lo) and np.allclose(pts.max(axis=0), hi)


def test_image_mapper_maps_like_world_to_image() -> None:
    data = np.full((100, 300), -1, np.int8)
    data[40:60, :] = 0
    grid = OccupancyGrid(data=data, resolution=0.05, origin=(0.0, 0.0))
    snap = Snapshot([Landmark("f", FRONTIER, (14.0, 2.5, 0.0))], robot=Pose2D(1.0, 2.5, 0.7))
    for facing in (False, True):
        to_px = image_mapper(grid, snap, size=512, trajectory=[(0.5, 2.4), (1.0, 2.5)], facing=facing)
        for xy in ((0.0, 0.0), (14.0, 2.5), (7.3, 1.1)):
            assert to_px(xy) == world_to_image(grid, snap, xy, size=512, trajectory=[(0.5, 2.4), (1.0, 2.5)],
                                               facing=facing)
