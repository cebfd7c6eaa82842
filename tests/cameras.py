"""Camera poses for render tests (optical frame: x right, y down, z forward)."""

from __future__ import annotations

import math

import numpy as np

from reasonnav.sim.world import free_rects


def camera(x: float, y: float, yaw: float, tilt: float, z: float) -> np.ndarray:
    """4x4 optical camera pose at (x, y, z) looking along ``yaw``, tilted up by ``tilt`` radians."""
    fwd = np.array([math.cos(yaw) * math.cos(tilt), math.sin(yaw) * math.cos(tilt), math.sin(tilt)])
    right = np.array([math.sin(yaw), -math.cos(yaw), 0.0])
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = right, np.cross(fwd, right), fwd, [x, y, z]
    return T


def free_space_cameras(plan, level: int, z: float, n: int, seed: int) -> list[np.ndarray]:
    """``n`` seeded cameras in the floor's free space, any heading, tilted within +-0.6 rad."""
    rng = np.random.default_rng(seed)
    rects = [r for r in free_rects(plan, level) if r[2] - r[0] > 1.0 and r[3] - r[1] > 1.0]
    out = []
    for _ in range(n):
        x0, y0, x1, y1 = rects[int(rng.integers(len(rects)))]
        out.append(camera(rng.uniform(x0 + 0.4, x1 - 0.4), rng.uniform(y0 + 0.4, y1 - 0.4),
                          rng.uniform(-math.pi, math.pi), rng.uniform(-0.6, 0.6), z))
    return out
