"""Large floors draw their walls as tiles (render mirror culls them); collisions keep one mesh."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p

from reasonnav.sim.generator import generate
from reasonnav.sim.world import WALL_TILE, SimWorld, free_rects, wall_faces, wall_tiles


def test_faces_are_cut_at_tile_borders_and_nothing_is_lost() -> None:
    plan = generate(seed=1, rooms=200, floors=1)
    world = SimWorld(plan, cull_renders=False)
    try:
        faces = wall_faces(free_rects(plan, plan.start.floor), world.bounds)
        boxes = [(0.0, 0.0, 2.0, 1.0, 1.0, 3.0), (40.0, 3.0, 2.0, 41.0, 4.0, 3.0)]
        tiles = wall_tiles(faces, boxes, world.bounds, WALL_TILE)
        pieces = [f for _, fs, _ in tiles for f in fs]
        assert math.isclose(sum(hi - lo for _, _, lo, hi, _ in pieces), sum(hi - lo for _, _, lo, hi, _ in faces),
                            rel_tol=1e-9)
        assert len(pieces) > len(faces)  # long corridor walls were cut
        for (cx, cy), fs, _ in tiles:
            for axis, c, lo, hi, _ in fs:
                x0, x1, y0, y1 = (lo, hi, c, c) if axis == "y" else (c, c, lo, hi)
                half = WALL_TILE / 2 + 1e-9
                assert cx - half <= x0 <= x1 <= cx + half and cy - half <= y0 <= y1 <= cy + half
        assert sorted(b for _, _, bs in tiles for b in bs) == sorted(boxes)
    finally:
        world.close()


def test_a_large_floor_shows_one_wall_id_and_its_collision_mesh_stays_whole() -> None:
    plan = generate(seed=1, rooms=200, floors=1)
    world = SimWorld(plan, cull_renders=False)
    try:
        level = plan.start.floor
        world.set_active_level(level)
        walls = world._floors[level].walls
        assert world._wall_tiles and set(world._wall_tiles.values()) == {walls}
        corridor = max(plan.floor(level).corridors, key=lambda c: abs(c.rect[2] - c.rect[0]))
        x0, y0, x1, y1 = corridor.rect
        x, y = (x0 + x1) / 2, (y0 + y1) / 2
        T = np.eye(4)
        T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = [0, -1, 0], [0, 0, -1], [1, 0, 0], [x, y, 1.45]
        _, _, seg = world.render(T, 160, 120, math.radians(69))
        assert (seg == walls).sum() > 1000 and not np.isin(seg, list(world._wall_tiles)).any()
        # The lidar's rays hit the one collision mesh, sideways through the corridor wall.
        hit = p.rayTest([x, y, 0.3], [x, y + 20.0, 0.3], physicsClientId=world.client)[0]
        assert hit[0] == walls
    finally:
        world.close()
