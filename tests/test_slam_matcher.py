"""The SLAM front end's scan matcher (navigation/slam.py) on exact, analytically cast scans.

The 200-room bench drive drifted in heading over a stretch without loop closures because the
point-to-line matcher erred by about 2.7e-4 rad per match (with a +1.8e-5 rad bias) even on
noise-free scans against a map built at the true poses: nearest-neighbour pairs across corners, onto
the far side of a wall, or onto map normals tilted by neighbourhoods spanning two walls. These tests
cast exact scans in a small scene with those features and check that the matcher (normal
compatibility, Tukey weights) stays at the truth where the plain Huber matcher does not.
"""

from __future__ import annotations

import math

import numpy as np

from reasonnav.navigation.slam import LocalMap, SlamConfig, scan_features, transform_points
from reasonnav.types import LaserScan, Pose2D

# Axis-aligned wall segments (x0, y0, x1, y1): a 2 m corridor along x with a 0.2 m thick south wall
# pierced by two door gaps (recesses with side faces), rooms behind them, a corner at the east end
# and a free-standing thin partition (both of its faces visible from the corridor's west end).
SEGMENTS = [
    (-8.0, 1.0, 8.0, 1.0),  # north wall
    (8.0, -1.0, 8.0, 1.0),  # east end (corner with both long walls)
    (-8.0, -1.0, -8.0, 1.0),  # west end
    (-8.0, -1.0, -3.0, -1.0), (-2.0, -1.0, 2.0, -1.0), (3.0, -1.0, 8.0, -1.0),  # south wall, corridor face
    (-3.0, -1.2, -3.0, -1.0), (-2.0, -1.2, -2.0, -1.0), (2.0, -1.2, 2.0, -1.0), (3.0, -1.2, 3.0, -1.0),  # jambs
    (-8.0, -1.2, -3.0, -1.2), (-2.0, -1.2, 2.0, -1.2), (3.0, -1.2, 8.0, -1.2),  # its room faces
    (-8.0, -4.0, 8.0, -4.0), (-3.5, -4.0, -3.5, -1.2), (3.6, -4.0, 3.6, -1.2),  # rooms behind the doors
    (-6.0, 0.2, -4.5, 0.2), (-6.0, 0.25, -4.5, 0.25),  # a thin partition in the corridor
]
INC = 2 * math.pi / 360


def cast(pose: np.ndarray, rays: int = 360, range_max: float = 12.0) -> LaserScan:
    """An exact lidar scan from ``pose`` (angles as the simulated lidar: -pi + i * 2 pi / rays)."""
    ang = -math.pi + INC * np.arange(rays)
    dx, dy = np.cos(pose[2] + ang), np.sin(pose[2] + ang)
    best = np.full(rays, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        for x0, y0, x1, y1 in SEGMENTS:
            if x0 == x1:
                t = (x0 - pose[0]) / dx
                u = pose[1] + t * dy
                hit = (u >= min(y0, y1)) & (u <= max(y0, y1))
            else:
                t = (y0 - pose[1]) / dy
                u = pose[0] + t * dx
                hit = (u >= min(x0, x1)) & (u <= max(x0, x1))
            ok = hit & (t > 1e-9) & (t < best)
            best[ok] = t[ok]
    best[best > range_max] = np.inf
    return LaserScan(angle_min=-math.pi, angle_increment=INC, ranges=best.astype(np.float32), range_max=range_max,
                     pose=Pose2D(float(pose[0]), float(pose[1]), float(pose[2])), stamp=0.0)


def local_map(poses: list[np.ndarray]) -> LocalMap:
    """The front end's local map: keyframe features at the true poses."""
    pts, nrm = [], []
    for p in poses:
        f, n = scan_features(cast(p))
        pts.append(transform_points(p, f))
        nrm.append(transform_points(np.array([0.0, 0.0, p[2]]), n))
    return LocalMap(np.concatenate(pts), np.concatenate(nrm))


def test_scan_features_orient_normals_towards_the_lidar() -> None:
    # The two faces of the thin partition, seen from either side, get opposite normals.
    for y, sign in ((0.7, 1.0), (-0.3, -1.0)):
        pose = np.array([-5.25, y, 0.0])
        pts, nrm = scan_features(cast(pose))
        world = transform_points(pose, pts)
        on = (np.abs(world[:, 0] + 5.25) < 0.5) & (np.abs(world[:, 1] - 0.225) < 0.05)
        assert on.sum() >= 5
        assert np.all(nrm[on, 1] * sign > 0.99), nrm[on]
    # Everywhere a normal points back at the lidar (the frame's origin).
    pts, nrm = scan_features(cast(np.array([0.5, 0.2, 0.3])))
    assert np.all(np.einsum("ij,ij->i", nrm, pts) < 0)
    assert np.allclose(np.linalg.norm(nrm, axis=1), 1.0)


def match_errors(compat: float, tukey: float) -> np.ndarray:
    """(x, y, yaw) errors of matches from near the true pose along the corridor, map at the true poses."""
    cfg = SlamConfig()
    rng = np.random.default_rng(3)
    errs = []
    for x in np.arange(-6.5, 6.6, 0.7):
        kfs = [np.array([x - 0.5 * k, 0.1 * math.sin(k), 0.05 * k]) for k in range(1, 5)]
        target = local_map(kfs)
        truth = np.array([x, 0.0, 0.02])
        feats, normals = scan_features(cast(truth), cfg.point_stride)
        guess = truth + rng.normal(0.0, [0.01, 0.01, 0.002])
        m = target.match(feats, guess, cfg.icp_max_dist, cfg.icp_iterations, cfg.sigma_point, normals=normals,
                         compat=compat, tukey=tukey)
        e = m.pose - truth
        errs.append(e)
    return np.array(errs)


def test_match_on_exact_scans_keeps_the_heading_where_plain_huber_does_not() -> None:
    cfg = SlamConfig()
    new = match_errors(cfg.normal_compat, cfg.icp_tukey)
    old = match_errors(0.0, 0.0)
    new_yaw, old_yaw = float(np.abs(new[:, 2]).mean()), float(np.abs(old[:, 2]).mean())
    print(f"mean |yaw error|: compatible normals + Tukey {new_yaw:.2e} rad, Huber only {old_yaw:.2e} rad")
    assert new_yaw < 1e-4
    assert new_yaw < 0.5 * old_yaw
    assert np.abs(new[:, 1]).max() < 2e-3  # across the corridor: fixed by both walls


def test_incompatible_normals_never_pair() -> None:
    # A map of only the partition's north face; a scan of only its south face (a thin wall seen from
    # the other side) has no compatible pair and the match stays at its guess.
    north = np.column_stack([np.linspace(-6.0, -4.5, 31), np.full(31, 0.25)])
    target = LocalMap(north, np.tile([0.0, 1.0], (31, 1)))
    south = np.column_stack([np.linspace(-6.0, -4.5, 31), np.full(31, 0.2)])
    guess = np.zeros(3)
    m = target.match(south, guess, 0.3, 8, 0.02, normals=np.tile([0.0, -1.0], (31, 1)), compat=0.96, tukey=0.03)
    assert np.allclose(m.pose, guess)
    pulled = target.match(south, guess, 0.3, 8, 0.02)  # without the check it snaps onto the wrong face
    assert pulled.pose[1] > 0.04


def test_matcher_settings_are_validated() -> None:
    import pytest

    from reasonnav.navigation.slam import SlamError

    with pytest.raises(SlamError, match="normal_compat"):
        SlamConfig(normal_compat=1.0).validate()
    with pytest.raises(SlamError, match="icp_tukey"):
        SlamConfig(icp_tukey=-0.01).validate()
    SlamConfig(normal_compat=0.0, icp_tukey=0.0).validate()  # both off: the Huber-only matcher
