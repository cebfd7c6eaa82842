"""View-frustum culling (``reasonnav.sim.view_cull``): fewer bodies drawn, the same pixels."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pybullet as p

import reasonnav.sim
from reasonnav.sim.floorplan import load_floorplan
from reasonnav.sim.generator import generate
from reasonnav.sim.view_cull import ViewCuller
from reasonnav.sim.world import SimWorld
from reasonnav.tests.cameras import camera, free_space_cameras

HOSPITAL = Path(reasonnav.sim.__file__).parent / "worlds" / "hospital.yaml"
HFOV = math.radians(69.0)


def _compare(plan, level: int, poses: list[np.ndarray], size: tuple[int, int], **kw) -> SimWorld:
    every, culled = SimWorld(plan, view_cull=False, **kw), SimWorld(plan, **kw)
    try:
        for w in (every, culled):
            w.set_active_level(level)
        for k, T in enumerate(poses):
            a, b = every.render(T, *size, HFOV), culled.render(T, *size, HFOV)
            assert all(np.array_equal(u, v) for u, v in zip(a, b, strict=True)), f"frame {k} differs"
        return culled
    finally:
        every.close()


def test_hospital_frames_are_identical_with_bodies_out_of_view_hidden() -> None:
    plan = load_floorplan(HOSPITAL)
    level = plan.start.floor
    levels = sorted(f.level for f in plan.floors)
    z = levels.index(level) * plan.floor_height + 1.3
    culled = _compare(plan, level, free_space_cameras(plan, level, z, 30, seed=3), (160, 120))
    try:
        stats = culled.culler.stats
        assert culled.mirror is None and stats.frames == 30
        assert stats.hidden > 20 and stats.hides > 0 and stats.restores > 0  # other floors, behind the camera
    finally:
        culled.close()


def test_full_resolution_and_people_walking_into_view() -> None:
    plan = load_floorplan(HOSPITAL)
    level = plan.start.floor
    npc = plan.floor(level).npcs[0]
    x, y = npc.pos
    z = sorted(f.level for f in plan.floors).index(level) * plan.floor_height + 1.3
    c = next(c for c in plan.floor(level).corridors if c.rect[0] <= x <= c.rect[2] and c.rect[1] <= y <= c.rect[3])
    yaw = 0.0 if (c.rect[2] - c.rect[0]) > (c.rect[3] - c.rect[1]) else math.pi / 2
    ux, uy = math.cos(yaw), math.sin(yaw)
    every, culled = SimWorld(plan, view_cull=False), SimWorld(plan)
    try:
        for w in (every, culled):
            w.set_active_level(level)
        T = camera(x - 2.0 * ux, y - 2.0 * uy, yaw, 0.0, z)
        seen = []
        for k in range(12):  # the person walks along the corridor from behind the camera to in front of it
            s = -4.0 + 0.5 * k
            for w in (every, culled):
                w.place_npc(npc.id, x + s * ux, y + s * uy, yaw)
            a, b = every.render(T, 320, 240, HFOV), culled.render(T, 320, 240, HFOV)
            assert all(np.array_equal(u, v) for u, v in zip(a, b, strict=True)), f"step {k} differs"
            seen.append(culled.npc_bodies[npc.id] in set(np.unique(b[2]).tolist()))
        assert not seen[0] and seen[-1]  # hidden while behind, drawn again once in view
    finally:
        every.close()
        culled.close()


def test_the_render_mirror_culls_too() -> None:
    plan = generate(seed=1, rooms=200, floors=1)
    level = plan.start.floor
    corridor = max(plan.floor(level).corridors, key=lambda c: abs(c.rect[2] - c.rect[0]) + abs(c.rect[3] - c.rect[1]))
    x0, y0, x1, y1 = corridor.rect
    poses = [camera(x0 + f * (x1 - x0), y0 + f * (y1 - y0), 0.7 * k, 0.0, 1.3)
             for k, f in enumerate(np.linspace(0.1, 0.9, 10))]
    culled = _compare(plan, level, poses, (160, 120), cull_renders=True)
    try:
        assert culled.mirror is not None and culled.mirror.culler is not None
        assert culled.mirror.culler.stats.hidden > 0
    finally:
        culled.close()


def test_colours_come_back_shape_by_shape() -> None:
    client = p.connect(p.DIRECT)
    try:
        vis = p.createVisualShapeArray(shapeTypes=[p.GEOM_BOX, p.GEOM_SPHERE], halfExtents=[[0.3, 0.3, 0.3], [0, 0, 0]],
                                       radii=[0.0, 0.3], visualFramePositions=[[0, 0, 0], [0, 0.8, 0]],
                                       rgbaColors=[[1, 0, 0, 1], [0, 1, 0, 1]], physicsClientId=client)
        body = p.createMultiBody(0, -1, vis, physicsClientId=client)
        view = p.computeViewMatrix([3, 0.4, 0], [0, 0.4, 0], [0, 0, 1])
        proj = p.computeProjectionMatrixFOV(60, 1, 0.1, 10)

        def frame() -> np.ndarray:
            return np.asarray(p.getCameraImage(64, 64, view, proj, renderer=p.ER_TINY_RENDERER,
                                               physicsClientId=client)[2])

        before = frame()
        culler = ViewCuller(client)
        culler.register(body, (0.0, 0.0, 0.0), 1.2)
        away = camera(10.0, 0.0, 0.0, 0.0, 0.0)  # looking away from the body
        culler.apply(away, HFOV, HFOV, 0.05, 40.0)
        assert culler.stats.hidden == 1 and not np.array_equal(frame(), before)
        towards = camera(3.0, 0.4, math.pi, 0.0, 0.0)
        culler.apply(towards, HFOV, HFOV, 0.05, 40.0)
        assert culler.stats.hidden == 0 and np.array_equal(frame(), before)
    finally:
        p.disconnect(client)
