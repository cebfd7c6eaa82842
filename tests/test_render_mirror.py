"""The render mirror: camera frames from a client holding only the bodies near the camera."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import reasonnav.sim
from reasonnav.sim.floorplan import load_floorplan
from reasonnav.sim.generator import generate
from reasonnav.sim.render_mirror import recipe_radius
from reasonnav.sim.world import SimWorld

HOSPITAL = Path(reasonnav.sim.__file__).parent / "worlds" / "hospital.yaml"


def _cam(x: float, y: float, yaw: float, z: float) -> np.ndarray:
    fwd = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    right = np.array([math.sin(yaw), -math.cos(yaw), 0.0])
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = right, np.array([0.0, 0.0, -1.0]), fwd, [x, y, z]
    return T


def _same(a: tuple[np.ndarray, ...], b: tuple[np.ndarray, ...]) -> bool:
    return all(np.array_equal(u, v, equal_nan=True) for u, v in zip(a, b, strict=True))


def _same_but_ties(a: tuple[np.ndarray, ...], b: tuple[np.ndarray, ...]) -> int:
    """Pixels where the frames differ; each must be a tie: the same depth, two coincident surfaces.

    In a building whose walls are drawn as tiles, the mirror holds bodies in another order than the
    world's client, and a pixel exactly on an edge two surfaces share (a door frame against a wall
    tile) shows whichever the renderer drew last.
    """
    assert np.array_equal(a[1], b[1], equal_nan=True)  # depth: every pixel
    differ = (a[2] != b[2]) | np.any(a[0] != b[0], axis=2)
    return int(differ.sum())


def _walk(plan, n: int, far: float = 40.0, ties: bool = False) -> tuple[SimWorld, SimWorld, int]:
    direct, culled = SimWorld(plan, cull_renders=False), SimWorld(plan, cull_renders=True)
    level = plan.start.floor
    direct.set_active_level(level)
    culled.set_active_level(level)
    corridor = max(plan.floor(level).corridors, key=lambda c: abs(c.rect[2] - c.rect[0]) + abs(c.rect[3] - c.rect[1]))
    x0, y0, x1, y1 = corridor.rect
    along_x = (x1 - x0) > (y1 - y0)
    z = direct.floor_z(level) + 1.3
    for k in range(n):
        f = 0.05 + 0.9 * k / (n - 1)
        x, y = (x0 + f * (x1 - x0), (y0 + y1) / 2) if along_x else ((x0 + x1) / 2, y0 + f * (y1 - y0))
        yaw = (0.0 if along_x else math.pi / 2) + 0.8 * math.sin(k / 3.0)
        T = _cam(x, y, yaw, z)
        a = direct.render(T, 160, 120, math.radians(69), far=far)
        b = culled.render(T, 160, 120, math.radians(69), far=far)
        if ties:
            assert _same_but_ties(a, b) <= 3, f"frame {k}: more than 3 tied pixels differ"
        else:
            assert _same(a, b), f"frame {k} differs"
    return direct, culled, level


def test_hospital_frames_are_pixel_identical_along_a_corridor() -> None:
    direct, culled, _ = _walk(load_floorplan(HOSPITAL), 24)
    try:
        assert culled.mirror is not None and direct.mirror is None
        assert culled.mirror.stats.frames == 24 and culled.mirror.stats.added > 0
    finally:
        direct.close()
        culled.close()


def test_a_large_building_renders_only_nearby_bodies_with_the_same_pixels() -> None:
    plan = generate(seed=1, rooms=200, floors=1)
    direct, culled, _ = _walk(plan, 16, far=20.0, ties=True)  # its walls are tiles (WALL_TILE_TRIANGLES)
    try:
        stats = culled.mirror.stats
        assert stats.held < len(culled.mirror.bodies) / 2  # most of the building is left out
        assert stats.removed > 0  # bodies left behind were dropped
    finally:
        direct.close()
        culled.close()


def test_segmentation_ids_are_the_world_clients_and_moves_are_followed() -> None:
    plan = load_floorplan(HOSPITAL)
    direct, culled = SimWorld(plan, cull_renders=False), SimWorld(plan, cull_renders=True)
    try:
        level = plan.start.floor
        for w in (direct, culled):
            w.set_active_level(level)
        npc = plan.floor(level).npcs[0]
        nid, body = npc.id, culled.npc_bodies[npc.id]
        x, y = npc.pos
        c = next(c for c in plan.floor(level).corridors
                 if c.rect[0] <= x <= c.rect[2] and c.rect[1] <= y <= c.rect[3])
        yaw = 0.0 if (c.rect[2] - c.rect[0]) > (c.rect[3] - c.rect[1]) else math.pi / 2
        for w in (direct, culled):  # the person steps 1.5 m along the corridor: both worlds follow
            w.place_npc(nid, x + 1.5 * math.cos(yaw), y + 1.5 * math.sin(yaw), yaw + math.pi)
        T = _cam(x - 1.0 * math.cos(yaw), y - 1.0 * math.sin(yaw), yaw, direct.floor_z(level) + 1.3)
        a = direct.render(T, 160, 120, math.radians(69))
        b = culled.render(T, 160, 120, math.radians(69))
        assert _same(a, b)
        assert body in set(np.unique(b[2]).tolist())  # the person, by the world's body id
    finally:
        direct.close()
        culled.close()


def test_unbounded_shapes_are_always_drawn() -> None:
    import pybullet as p

    assert recipe_radius(False, {"shapeType": p.GEOM_BOX, "halfExtents": [1.0, 2.0, 2.0]}) == pytest.approx(3.0)
    assert recipe_radius(False, {"shapeType": p.GEOM_PLANE}) == math.inf


def test_by_default_the_mirror_is_used_only_in_large_worlds() -> None:
    from reasonnav.sim.world import CULL_MIN_BODIES

    T = _cam(2.5, 1.2, 0.0, 1.3)
    small = SimWorld(load_floorplan(HOSPITAL))
    large = SimWorld(generate(seed=1, rooms=200, floors=1))
    try:
        assert len(small.mirror.bodies) < CULL_MIN_BODIES <= len(large.mirror.bodies)
        small.render(T, 160, 120, math.radians(69))
        large.render(T, 160, 120, math.radians(69))
        assert small.mirror is None and large.mirror is not None and large.mirror.stats.frames == 1
    finally:
        small.close()
        large.close()
