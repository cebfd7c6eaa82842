"""Floors and ceilings drawn analytically into camera frames (``SimWorld(analytic_planes=True)``)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import reasonnav.sim
from reasonnav.sim.floorplan import load_floorplan
from reasonnav.sim.generator import generate
from reasonnav.sim.world import SimWorld
from reasonnav.tests.cameras import free_space_cameras

HOSPITAL = Path(reasonnav.sim.__file__).parent / "worlds" / "hospital.yaml"
HFOV = math.radians(69.0)


def _compare(world: SimWorld, poses: list[np.ndarray], size: tuple[int, int],
             reference: SimWorld) -> tuple[int, float]:
    """Frames with the planes rasterised (by ``reference``, built with ``analytic_planes=False``) and
    drawn analytically by ``world``: (floor/ceiling pixels, worst relative depth difference)."""
    plane_px, worst = 0, 0.0
    bodies = {q[0] for qs in world._planes.values() for q in qs}
    for T in poses:
        rgb_a, depth_a, seg_a = reference.render(T, *size, HFOV)
        rgb_b, depth_b, seg_b = world.render(T, *size, HFOV)
        assert np.array_equal(seg_a, seg_b) and np.array_equal(rgb_a, rgb_b)
        assert np.array_equal(np.isfinite(depth_a), np.isfinite(depth_b))
        fin = np.isfinite(depth_a)
        worst = max(worst, float(np.max(np.abs(depth_a[fin] - depth_b[fin]) / depth_a[fin])))
        plane_px += int(np.isin(seg_a, list(bodies)).sum())
    return plane_px, worst


def test_hospital_frames_match_the_rasterised_planes() -> None:
    plan = load_floorplan(HOSPITAL)
    world, reference = SimWorld(plan), SimWorld(plan, analytic_planes=False)
    try:
        level = plan.start.floor
        world.set_active_level(level)
        reference.set_active_level(level)
        z = world.floor_z(level) + 1.45
        px, worst = _compare(world, free_space_cameras(plan, level, z, 30, 0), (160, 120), reference)
        assert px > 30 * 160 * 120 * 0.2  # the floor and ceiling fill a good part of every frame
        assert worst < 1e-4  # z-buffer rounding only
        px, worst = _compare(world, free_space_cameras(plan, level, z, 2, 1), (960, 720), reference)
        assert px > 0 and worst < 1e-4
        # A rolled camera (not the robot's, but any caller's) takes the per-pixel path.
        rolled = []
        for T in free_space_cameras(plan, level, z, 6, 4):
            c, s = math.cos(0.3), math.sin(0.3)
            R = T.copy()
            R[:3, 0], R[:3, 1] = c * T[:3, 0] + s * T[:3, 1], -s * T[:3, 0] + c * T[:3, 1]
            rolled.append(R)
        px, worst = _compare(world, rolled, (160, 120), reference)
        assert px > 0 and worst < 1e-4
    finally:
        world.close()
        reference.close()


def test_multi_floor_building_with_every_floor_in_place_and_the_render_mirror() -> None:
    plan = generate(rooms=24, floors=2, seed=3)
    reference = SimWorld(plan, cull_renders=False, analytic_planes=False)
    try:
        top = max(reference.levels)
        z = reference.floor_z(top) + 1.45  # every floor in place: the lower floor lies beyond the planes
        for cull in (False, True):
            world = SimWorld(plan, cull_renders=cull)
            try:
                px, worst = _compare(world, free_space_cameras(plan, top, z, 12, 2), (160, 120), reference)
                assert px > 0 and worst < 1e-4
                if cull:  # the mirror never holds the planes
                    assert world.mirror is not None
                    assert not any(b in world.mirror.bodies for qs in world._planes.values() for b, _, _ in qs)
            finally:
                world.close()
    finally:
        reference.close()


def test_planes_are_learnt_in_their_shaded_colour() -> None:
    world = SimWorld(load_floorplan(HOSPITAL))
    try:
        (floor, zf, _), (ceiling, zc, _) = world._planes[world.levels[0]]
        assert zc > zf
        f, c = world._plane_colour(floor, zf, up=True), world._plane_colour(ceiling, zc, up=False)
        assert f.dtype == np.uint8 and not np.array_equal(f, c)
        assert int(c[0]) > int(f[0])  # a light ceiling over a darker floor
    finally:
        world.close()
