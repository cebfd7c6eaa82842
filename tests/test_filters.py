"""Filters and 3D geometry on synthetic planar depth images (analytic ray casting)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reasonnav.perception.detector import Detection
from reasonnav.perception.filters import (
    FilterConfig,
    approach_pose,
    cross_product_normal,
    filter_detection,
    paper_filters,
)
from reasonnav.types import CameraFrame

W, H = 320, 240
FX = FY = 260.0


def camera_pose(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    """world_T_cam for a level camera at (x, y, z) looking along map yaw ``yaw``."""
    t = np.eye(4)
    fwd = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    right = np.array([math.sin(yaw), -math.cos(yaw), 0.0])
    down = np.array([0.0, 0.0, -1.0])
    t[:3, 0], t[:3, 1], t[:3, 2], t[:3, 3] = right, down, fwd, (x, y, z)
    return t


def wall_frame(
    cam: tuple[float, float, float, float],
    wall_point: tuple[float, float],
    wall_normal_yaw: float,
    plates: list[tuple[int, float, float, float, float]] = (),
    stamp: float = 0.0,
) -> CameraFrame:
    """Ray-cast a vertical infinite wall with rectangular plates on it.

    Args:
        cam: (x, y, z, yaw) of the camera.
        wall_point: a point (x, y) on the wall.
        wall_normal_yaw: map yaw of the wall's face normal.
        plates: (body id, offset along the wall from wall_point (m, along normal+90 deg), z centre,
            width, height).
    """
    pose = camera_pose(*cam)
    fx, fy, cx, cy = FX, FY, W / 2.0, H / 2.0
    uu, vv = np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5)
    dirs_cam = np.stack([(uu - cx) / fx, (vv - cy) / fy, np.ones_like(uu)], axis=-1)
    dirs = dirs_cam @ pose[:3, :3].T
    o = pose[:3, 3]
    n = np.array([math.cos(wall_normal_yaw), math.sin(wall_normal_yaw), 0.0])
    p0 = np.array([wall_point[0], wall_point[1], 0.0])
    denom = dirs @ n
    with np.errstate(divide="ignore", invalid="ignore"):
        s = ((p0 - o) @ n) / denom
    hit = np.isfinite(s) & (s > 0)
    depth = np.where(hit, s, np.inf).astype(np.float32)  # dirs_cam has z = 1, so s is optical depth
    pts = o + dirs * np.where(hit, s, 0.0)[..., None]
    along = np.array([-n[1], n[0], 0.0])
    seg = np.full((H, W), -1, dtype=np.int32)
    seg[hit] = 1  # the wall itself
    rgb = np.full((H, W, 3), 180, np.uint8)
    for body, off, zc, w, h in plates:
        a = (pts - p0) @ along
        m = hit & (np.abs(a - off) <= w / 2) & (np.abs(pts[..., 2] - zc) <= h / 2)
        seg[m] = body
        rgb[m] = (40, 40, 200)
    return CameraFrame(rgb=rgb, depth=depth, intrinsics=(fx, fy, cx, cy), world_T_cam=pose, stamp=stamp,
                       segmentation=seg)


def box_of(mask: np.ndarray) -> tuple[float, float, float, float]:
    r = np.nonzero(mask.any(axis=1))[0]
    c = np.nonzero(mask.any(axis=0))[0]
    return (float(c[0]), float(r[0]), float(c[-1] + 1), float(r[-1] + 1))


def test_paper_thresholds() -> None:
    f = paper_filters()
    assert f["door"].min_confidence == 0.3 and f["door"].width == (0.5, 2.5) and f["door"].height == (0.5, 3.0)
    assert f["room label"].min_confidence == 0.04 and f["room label"].width == (0.0, 0.4)
    assert f["room label"].height == (0.0, 0.15)
    assert f["directions sign"].min_confidence == 0.03 and f["directions sign"].width == (0.35, 0.5)
    assert f["directions sign"].height == (0.2, 0.5)
    assert f["person"].min_confidence == 0.3 and f["person"].width is None and f["person"].height is None
    assert set(f) == {"door", "room label", "directions sign", "person", "elevator", "button panel"}


@pytest.mark.parametrize("normal_yaw", [math.pi, math.radians(150), math.radians(-140)])
def test_cross_product_normal_on_plane(normal_yaw: float) -> None:
    # Camera at origin looking East; wall 3 m ahead, possibly oblique.
    frame = wall_frame((0.0, 0.0, 1.2, 0.0), (3.0, 0.0), normal_yaw)
    n = cross_product_normal(frame, W / 2, H / 2, 20.0)
    assert n is not None
    nh = n[:2] / np.linalg.norm(n[:2])
    # Up to sign, the horizontal normal equals the wall's.
    assert abs(abs(nh @ [math.cos(normal_yaw), math.sin(normal_yaw)]) - 1.0) < 1e-3
    assert abs(n[2]) < 1e-3


def _filtered(frame: CameraFrame, label: str, conf: float, body: int, use_mask: bool = True):
    mask = frame.segmentation == body
    det = Detection(label, box_of(mask), conf, source_id=body, mask=mask if use_mask else None)
    return filter_detection(det, frame, FilterConfig())


@pytest.mark.parametrize("use_mask", [True, False])
def test_door_position_size_and_approach(use_mask: bool) -> None:
    # Wall along y at x = 3 facing West (toward the camera), a 1.0 x 2.0 m door centred at y = 0.5.
    frame = wall_frame((0.0, 0.0, 1.2, math.radians(10)), (3.0, 0.0), math.pi, [(7, -0.5, 1.0, 1.0, 2.0)])
    obs, reason = _filtered(frame, "door", 0.5, 7, use_mask)
    assert reason == "" and obs is not None
    assert obs.category == "door"
    assert math.hypot(obs.position[0] - 3.0, obs.position[1] - 0.5) < 0.05
    # Box center is the door's centre height (z = 1.0) for a fully visible door.
    assert abs(obs.position[2] - 1.0) < 0.1
    # Without a mask the box of the (slightly oblique) trapezoid overestimates a little.
    tol = 0.1 if use_mask else 0.15
    assert abs(obs.size[0] - 1.0) < tol and abs(obs.size[1] - 2.0) < tol
    assert abs(math.remainder(obs.normal_yaw - math.pi, 2 * math.pi)) < 0.05
    ap = obs.approach
    assert ap is not None
    assert abs(ap.x - (3.0 - 1.2)) < 0.06 and abs(ap.y - 0.5) < 0.06
    assert abs(math.remainder(ap.yaw - 0.0, 2 * math.pi)) < 0.05


def test_oblique_wall_normal_points_to_camera_side() -> None:
    # Corridor wall along x at y = 1.2 (face pointing South), seen obliquely from (0, 0) looking 45 deg.
    frame = wall_frame((0.0, 0.0, 1.2, math.radians(45)), (0.0, 1.2), -math.pi / 2, [(9, 2.0, 1.0, 1.0, 2.0)])
    obs, reason = _filtered(frame, "door", 0.5, 9)
    assert obs is not None, reason
    assert abs(math.remainder(obs.normal_yaw + math.pi / 2, 2 * math.pi)) < 0.08
    # Mask extents recover the true width despite the oblique view.
    assert abs(obs.size[0] - 1.0) < 0.12
    assert obs.approach is not None and obs.approach.y < 1.2 - 1.0


def test_confidence_and_size_filters() -> None:
    frame = wall_frame(
        (0.0, 0.0, 1.5, 0.0),
        (3.0, 0.0),
        math.pi,
        [(2, 0.0, 1.6, 0.42, 0.3), (3, 1.0, 1.6, 0.8, 0.3), (4, -1.0, 1.5, 0.3, 0.12), (5, -1.0, 1.0, 0.3, 0.3)],
    )
    assert _filtered(frame, "directions sign", 0.05, 2)[1] == ""
    assert _filtered(frame, "directions sign", 0.02, 2)[1] == "confidence"
    assert _filtered(frame, "directions sign", 0.05, 3)[1] == "width"  # 0.8 m wide is no sign
    assert _filtered(frame, "room label", 0.05, 4)[1] == ""
    assert _filtered(frame, "room label", 0.03, 4)[1] == "confidence"
    assert _filtered(frame, "room label", 0.05, 5)[1] == "height"  # 0.3 m tall is no room label
    assert _filtered(frame, "door", 0.9, 2)[1] == "width"  # a sign-sized box is no door
    assert _filtered(frame, "person", 0.31, 3)[1] == ""  # no size filter for people
    assert _filtered(frame, "person", 0.29, 3)[1] == "confidence"
    det = Detection("poster", (0, 0, 10, 10), 0.9)
    assert filter_detection(det, frame, FilterConfig())[1] == "label"


def test_no_depth_is_rejected() -> None:
    frame = wall_frame((0.0, 0.0, 1.5, 0.0), (3.0, 0.0), math.pi)
    frame.depth[:] = np.inf
    det = Detection("door", (100, 50, 200, 200), 0.9)
    assert filter_detection(det, frame, FilterConfig()) == (None, "depth")


def test_approach_pose_math() -> None:
    p = approach_pose((1.0, 2.0, 1.0), math.pi / 2, 1.5)
    assert p.x == pytest.approx(1.0) and p.y == pytest.approx(3.5)
    assert math.remainder(p.yaw + math.pi / 2, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)


def test_detection_rejects_bad_box() -> None:
    with pytest.raises(ValueError, match="u0 < u1"):
        Detection("door", (10, 10, 5, 20), 0.5)


def _sequential_ransac(points: np.ndarray, tol: float = 0.03, iters: int = 60, seed: int = 0):
    """RANSAC one hypothesis at a time (the loop the batched version replaced)."""
    rng = np.random.default_rng(seed)
    best_count, best = 0, None
    for _ in range(iters):
        a, b, c = points[rng.choice(len(points), 3, replace=False)]
        n = np.cross(b - a, c - a)
        if np.linalg.norm(n) < 1e-9:
            continue
        n /= np.linalg.norm(n)
        inl = np.abs((points - a) @ n) < tol
        if int(inl.sum()) > best_count:
            best_count, best = int(inl.sum()), inl
    return best_count, best


def test_batched_ransac_picks_the_sequential_plane() -> None:
    from reasonnav.perception.filters import ransac_plane

    rng = np.random.default_rng(4)
    for trial in range(20):
        n_in, n_out = int(rng.integers(30, 400)), int(rng.integers(0, 300))
        normal = rng.normal(size=3)
        normal /= np.linalg.norm(normal)
        basis = np.linalg.svd(normal[None])[2][1:]
        inl = rng.uniform(-1, 1, (n_in, 2)) @ basis + rng.normal(0, 0.005, (n_in, 1)) * normal + 2.0
        pts = np.vstack([inl, rng.uniform(-1, 3, (n_out, 3))])
        count, best = _sequential_ransac(pts, seed=trial)
        got = ransac_plane(pts, seed=trial)
        if best is None or count < max(10, len(pts) // 3):
            assert got is None
            continue
        assert got is not None
        ref_inliers = pts[best]
        assert np.allclose(got[1], ref_inliers.mean(axis=0), atol=1e-9)
        assert abs(abs(float(got[0] @ normal)) - 1.0) < 1e-2
