"""From detections to 3D observations: the paper's filters and geometry.

Source: the paper's appendix "Object Detection Details". Each detection is kept only if its
confidence passes a per-category threshold and its metric size (from the box unprojected to 3D
with depth) lies in a per-category range. The unprojected box centre is the object's 3D position;
the approach orientation comes from the cross product of the vectors from the centre to the
points unprojected 20 px to the left and 20 px below (the surface normal), turned toward the
camera. The approach pose stands a category-specific distance in front of the object, facing it.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from reasonnav.perception.detector import Detection
from reasonnav.perception.landmarks import DETECTOR_LABELS
from reasonnav.types import CameraFrame, Pose2D, wrap_angle

Range = tuple[float, float]


@dataclass(frozen=True)
class CategoryFilter:
    """Filter and approach settings for one detector label.

    Attributes:
        min_confidence: keep detections scoring at least this.
        width: open range (lo, hi) of the metric box width, metres; None for no width filter.
        height: open range (lo, hi) of the metric box height, metres; None for no height filter.
        approach_distance: metres in front of the object (along its normal) to stand.
        normal_mode: ``"surface"`` takes the approach direction from the surface normal (paper);
            ``"toward_camera"`` points it at the camera (for people, whose surface is not planar).
        plane_source: where the object's surface plane is measured: ``"mask"`` on the object's
            own pixels (the paper's cross product at the box centre, plane fit as fallback) or
            ``"surround"`` on the wall around the box (doorways: the box centre sees into the
            room and the leaf, not the door's plane).
        center_offset: metres to push the position back along the view ray from the visible
            surface to the object's centre (a person's body is ~0.4 m deep).
    """

    min_confidence: float
    width: Range | None = None
    height: Range | None = None
    approach_distance: float = 1.2
    normal_mode: Literal["surface", "toward_camera"] = "surface"
    plane_source: Literal["mask", "surround"] = "mask"
    center_offset: float = 0.0


def paper_filters() -> dict[str, CategoryFilter]:
    """Per-label filters: the paper's numbers where it gives them, ours (marked) elsewhere."""
    return {
        # Paper appendix "Object Detection Details": door conf 0.3, width (0.5, 2.5), height (0.5, 3).
        # Ours: the door's plane is measured on the wall around it (an open doorway has no surface).
        "door": CategoryFilter(0.3, (0.5, 2.5), (0.5, 3.0), approach_distance=1.2, plane_source="surround"),
        # Paper: room label conf 0.04, width (0, 0.4), height (0, 0.15). Approach closer: a plate is small.
        "room label": CategoryFilter(0.04, (0.0, 0.4), (0.0, 0.15), approach_distance=0.9),
        # Paper: directions sign conf 0.03, width (0.35, 0.5), height (0.2, 0.5).
        "directions sign": CategoryFilter(0.03, (0.35, 0.5), (0.2, 0.5), approach_distance=1.2),
        # Paper: person conf 0.3, no other filtering. Ours: approach from the camera side; the
        # visible front is ~0.2 m before the body's centre.
        "person": CategoryFilter(0.3, None, None, approach_distance=1.2, normal_mode="toward_camera",
                                 center_offset=0.2),
        # Ours (the paper gives no numbers): an elevator door is 0.6-3 m wide and 1.5-3.2 m tall;
        # stand 1.5 m off so the opening door does not touch the robot.
        "elevator": CategoryFilter(0.3, (0.6, 3.0), (1.5, 3.2), approach_distance=1.5, plane_source="surround"),
        # Ours: a call-button panel is a small plate (3-50 cm wide, 3-60 cm tall), reached from 0.6 m.
        "button panel": CategoryFilter(0.05, (0.03, 0.5), (0.03, 0.6), approach_distance=0.6),
    }


@dataclass
class FilterConfig:
    """All filter settings.

    Attributes:
        categories: per detector label; labels not listed are dropped.
        normal_offset_px: pixel offset of the left / below points for the normal (paper: 20 px).
        min_depth: nearest usable depth, metres.
        max_depth: farthest usable depth, metres (beyond it the depth camera is unreliable).
        min_valid_pixels: fewest valid depth pixels needed to place an object.
        max_points: most mask points used for size and plane fits (subsampled beyond).
    """

    categories: dict[str, CategoryFilter] = field(default_factory=paper_filters)
    normal_offset_px: float = 20.0
    min_depth: float = 0.2
    max_depth: float = 10.0
    min_valid_pixels: int = 5
    max_points: int = 3000


@dataclass
class Observation:
    """One filtered detection placed in the map frame.

    Attributes:
        label: detector label (``door``, ``directions sign``...).
        category: landmark category (``door``, ``sign``...; see ``landmarks.DETECTOR_LABELS``).
        position: (x, y, z) object centre in the map frame, metres.
        normal_yaw: map-frame yaw the object's face points to (toward the camera side), radians.
        size: (width, height) metres.
        confidence: detector score.
        stamp: frame time, robot-clock seconds.
        source_id: simulator body id (evaluation only), else None.
        approach: where to stand to face the object.
        floor: building floor of the frame.
    """

    label: str
    category: str
    position: tuple[float, float, float]
    normal_yaw: float
    size: tuple[float, float]
    confidence: float
    stamp: float
    source_id: int | None = None
    approach: Pose2D | None = None
    floor: int = 0

    @property
    def xy(self) -> tuple[float, float]:
        """(x, y) map-frame position, metres."""
        return (self.position[0], self.position[1])


# ----------------------------------------------------------------------------------------------
# Geometry
# ----------------------------------------------------------------------------------------------


def unproject_pixels(frame: CameraFrame, us: np.ndarray, vs: np.ndarray, depths: np.ndarray) -> np.ndarray:
    """Vectorised :meth:`CameraFrame.unproject`.

    Args:
        frame: the frame (intrinsics and camera pose).
        us: columns, pixels.
        vs: rows, pixels.
        depths: metres along the optical axis.

    Returns:
        (N, 3) map-frame points, metres.
    """
    fx, fy, cx, cy = frame.intrinsics
    d = np.asarray(depths, dtype=np.float64)
    pc = np.stack([(np.asarray(us) - cx) / fx * d, (np.asarray(vs) - cy) / fy * d, d], axis=-1)
    rot = frame.world_T_cam[:3, :3]
    return pc @ rot.T + frame.world_T_cam[:3, 3]


def _box_ints(frame: CameraFrame, box: tuple[float, float, float, float]) -> tuple[int, int, int, int]:
    u0, v0, u1, v1 = box
    w, h = frame.width, frame.height
    return (
        int(np.clip(math.floor(u0), 0, w - 1)),
        int(np.clip(math.floor(v0), 0, h - 1)),
        int(np.clip(math.ceil(u1), 1, w)),
        int(np.clip(math.ceil(v1), 1, h)),
    )


def object_pixels(
    frame: CameraFrame, det: Detection, config: FilterConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The object's pixels with valid depth: the mask inside the box, else the box's central half.

    Returns:
        (vs, us, depths) arrays, possibly empty.
    """
    a0, b0, a1, b1 = _box_ints(frame, det.box)
    depth = frame.depth[b0:b1, a0:a1]
    valid = np.isfinite(depth) & (depth > config.min_depth) & (depth < config.max_depth)
    if det.mask is not None and det.mask.shape == frame.depth.shape:
        sel = valid & det.mask[b0:b1, a0:a1]
    else:
        # Without a mask the box edges often see background: use the central half of the box.
        hh, ww = depth.shape
        core = np.zeros_like(valid)
        core[hh // 4 : max(hh // 4 + 1, hh - hh // 4), ww // 4 : max(ww // 4 + 1, ww - ww // 4)] = True
        sel = valid & core
    vs, us = np.nonzero(sel)
    return vs + b0, us + a0, depth[sel].astype(np.float64)


def _subsample(n: int, k: int) -> np.ndarray:
    return np.arange(n) if n <= k else np.linspace(0, n - 1, k).astype(int)


def _object_points(
    frame: CameraFrame, us: np.ndarray, vs: np.ndarray, ds: np.ndarray, config: FilterConfig
) -> np.ndarray:
    idx = _subsample(len(ds), config.max_points)
    return unproject_pixels(frame, us[idx], vs[idx], ds[idx])


def metric_size(
    frame: CameraFrame,
    det: Detection,
    depth: float,
    points: np.ndarray | None,
    plane: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[float, float]:
    """Object (width, height) in metres.

    With an instance mask the extent of its unprojected points is used: height is the vertical
    extent; width the extent along the surface's horizontal tangent (or, without a surface normal,
    the principal horizontal direction), which is right for oblique views too. Without a mask the
    box corners are unprojected (the paper's method): onto the surface plane when it is known,
    else at the object's depth.

    Args:
        frame: the frame.
        det: the detection.
        depth: the object's robust depth, metres.
        points: (N, 3) unprojected mask points, or None.
        plane: the surface (unit normal, point), if known.
    """
    normal = None if plane is None else plane[0]
    if points is not None and len(points) >= 20:
        z = points[:, 2]
        z1, z99 = np.percentile(z, [1, 99])
        height = float(z99 - z1)
        xy = points[:, :2] - points[:, :2].mean(axis=0)
        if normal is not None and np.linalg.norm(normal[:2]) > 0.3:
            axis = np.array([-normal[1], normal[0]]) / np.linalg.norm(normal[:2])
        else:
            _, _, vt = np.linalg.svd(xy, full_matrices=False)
            axis = vt[0]
        proj = xy @ axis
        p1, p99 = np.percentile(proj, [1, 99])
        width = float(p99 - p1)
        return (width, height)
    u0, v0, u1, v1 = det.box
    c = unproject_pixels(frame, np.array([u0, u1, u0]), np.array([v0, v0, v1]), np.full(3, depth))
    if plane is not None:
        on_plane = [ray_plane_point(frame, u, v, *plane) for u, v in ((u0, v0), (u1, v0), (u0, v1))]
        if all(q is not None for q in on_plane):
            c = np.array(on_plane)
    return (float(np.linalg.norm(c[1] - c[0])), float(np.linalg.norm(c[2] - c[0])))


@functools.lru_cache(maxsize=4096)
def _hypotheses(n_pts: int, iters: int, seed: int) -> np.ndarray:
    """RANSAC's ``iters`` seeded 3-point samples of ``n_pts`` points (iters x 3, read-only).

    They depend only on these three numbers, and drawing them (60 ``Generator.choice`` calls) cost
    more than scoring them, so they are drawn once per point count.
    """
    rng = np.random.default_rng(seed)
    tri = np.array([rng.choice(n_pts, 3, replace=False) for _ in range(iters)])
    tri.flags.writeable = False
    return tri


def ransac_plane(
    points: np.ndarray, tol: float = 0.03, iters: int = 60, seed: int = 0
) -> tuple[np.ndarray, np.ndarray] | None:
    """Dominant plane of (N, 3) points by RANSAC, refined by least squares on its inliers.

    Args:
        points: map-frame points, metres.
        tol: inlier distance, metres.
        iters: random 3-point hypotheses (seeded: results are reproducible).
        seed: random seed.

    Returns:
        (unit normal, a point on the plane), or None when no plane holds a third of the points.
    """
    n_pts = len(points)
    if n_pts < 10:
        return None
    # The same seeded hypotheses as one-at-a-time RANSAC, scored all at once: (points x hypotheses).
    tri = _hypotheses(n_pts, iters, seed)
    a, b, c = points[tri[:, 0]], points[tri[:, 1]], points[tri[:, 2]]
    normals = np.cross(b - a, c - a)
    norms = np.linalg.norm(normals, axis=1)
    good = norms >= 1e-9
    normals[good] /= norms[good, None]
    dist = np.abs(points @ normals.T - np.einsum("ij,ij->i", a, normals))
    counts = np.where(good, (dist < tol).sum(axis=0), -1)
    k = int(np.argmax(counts))  # the first best hypothesis, as the sequential loop keeps
    best_count = int(counts[k])
    best = dist[:, k] < tol if best_count > 0 else None
    if best is None or best_count < max(10, n_pts // 3):
        return None
    inliers = points[best]
    n = plane_normal(inliers)
    if n is None:
        return None
    return n, inliers.mean(axis=0)


def surround_points(frame: CameraFrame, det: Detection, ref_depth: float, config: FilterConfig) -> np.ndarray:
    """Unprojected pixels in bands just left, right and above the box, at depths near ``ref_depth``.

    These see the wall a door or elevator is set in. Pixels of other objects in the mask's bands
    are left out when the detection has a mask (they are the object, not the wall).
    """
    u0, v0, u1, v1 = det.box
    bw = float(np.clip(0.3 * det.width_px, 6.0, 30.0))
    gap = 3.0
    regions = [
        (u0 - gap - bw, v0, u0 - gap, v1),
        (u1 + gap, v0, u1 + gap + bw, v1),
        (u0, v0 - gap - bw, u1, v0 - gap),
    ]
    vs_all, us_all, ds_all = [], [], []
    tol = max(1.0, 0.3 * ref_depth)
    for ra, rb, rc, rd in regions:
        a0, b0, a1, b1 = (
            int(np.clip(math.floor(ra), 0, frame.width)),
            int(np.clip(math.floor(rb), 0, frame.height)),
            int(np.clip(math.ceil(rc), 0, frame.width)),
            int(np.clip(math.ceil(rd), 0, frame.height)),
        )
        if a1 <= a0 or b1 <= b0:
            continue
        d = frame.depth[b0:b1, a0:a1]
        ok = np.isfinite(d) & (d > config.min_depth) & (d < config.max_depth) & (np.abs(d - ref_depth) < tol)
        if det.mask is not None:
            ok &= ~det.mask[b0:b1, a0:a1]
        vs, us = np.nonzero(ok)
        vs_all.append(vs + b0)
        us_all.append(us + a0)
        ds_all.append(d[ok].astype(np.float64))
    if not vs_all:
        return np.zeros((0, 3))
    vs, us, ds = np.concatenate(vs_all), np.concatenate(us_all), np.concatenate(ds_all)
    idx = _subsample(len(ds), config.max_points)
    return unproject_pixels(frame, us[idx], vs[idx], ds[idx])


def surround_depth(frame: CameraFrame, det: Detection, config: FilterConfig) -> float | None:
    """Median valid depth in the bands just left and right of the box (the wall a door is set in), or None.

    The bands span the box's middle half in height, ``0.3 x`` its width (6-30 px) wide, 3 px out.
    """
    u0, v0, u1, v1 = det.box
    bw = float(np.clip(0.3 * det.width_px, 6.0, 30.0))
    h = v1 - v0
    rows = (int(np.clip(math.floor(v0 + 0.25 * h), 0, frame.height)), int(np.clip(math.ceil(v1 - 0.25 * h), 0,
                                                                                    frame.height)))
    found = []
    for ra, rc in ((u0 - 3.0 - bw, u0 - 3.0), (u1 + 3.0, u1 + 3.0 + bw)):
        a0, a1 = int(np.clip(math.floor(ra), 0, frame.width)), int(np.clip(math.ceil(rc), 0, frame.width))
        if a1 <= a0 or rows[1] <= rows[0]:
            continue
        d = frame.depth[rows[0]:rows[1], a0:a1]
        found.append(d[np.isfinite(d) & (d > config.min_depth) & (d < config.max_depth)])
    vals = np.concatenate(found) if found else np.zeros(0)
    return float(np.median(vals)) if len(vals) >= config.min_valid_pixels else None


def ray_plane_point(frame: CameraFrame, u: float, v: float, normal: np.ndarray, point: np.ndarray) -> np.ndarray | None:
    """Where the ray through pixel (u, v) meets a plane; None if (nearly) parallel or behind."""
    o = frame.world_T_cam[:3, 3]
    ray = unproject_pixels(frame, np.array([u]), np.array([v]), np.array([1.0]))[0] - o
    denom = float(ray @ normal)
    if abs(denom) < 1e-6 * np.linalg.norm(ray):
        return None
    s = float((point - o) @ normal) / denom  # ray has optical depth 1, so s is the depth
    if s <= 0:
        return None
    return o + s * ray


def _local_depth(frame: CameraFrame, u: float, v: float, mask: np.ndarray | None, config: FilterConfig) -> float | None:
    """Median valid depth in the 5x5 window at (u, v), restricted to the mask; None if none."""
    iu, iv = int(round(u)), int(round(v))
    if not (0 <= iu < frame.width and 0 <= iv < frame.height):
        return None
    a0, a1 = max(iu - 2, 0), min(iu + 3, frame.width)
    b0, b1 = max(iv - 2, 0), min(iv + 3, frame.height)
    d = frame.depth[b0:b1, a0:a1]
    ok = np.isfinite(d) & (d > config.min_depth) & (d < config.max_depth)
    if mask is not None:
        ok &= mask[b0:b1, a0:a1]
    if ok.sum() < 3:
        return None
    return float(np.median(d[ok]))


def cross_product_normal(
    frame: CameraFrame, u: float, v: float, offset_px: float, mask: np.ndarray | None = None,
    config: FilterConfig | None = None,
) -> np.ndarray | None:
    """The paper's surface normal at pixel (u, v): (p_left - p) x (p_below - p).

    Points are unprojected with their own depth (5x5 median), ``offset_px`` to the left and below.

    Returns:
        A unit (3,) map-frame vector (not yet oriented), or None where depth is missing, leaves
        the mask, or jumps (a depth edge, not a surface).
    """
    config = config or FilterConfig()
    dc = _local_depth(frame, u, v, mask, config)
    dl = _local_depth(frame, u - offset_px, v, mask, config)
    db = _local_depth(frame, u, v + offset_px, mask, config)
    if dc is None or dl is None or db is None:
        return None
    if abs(dl - dc) > 0.5 * dc or abs(db - dc) > 0.5 * dc:
        return None
    p = unproject_pixels(frame, np.array([u, u - offset_px, u]), np.array([v, v, v + offset_px]),
                         np.array([dc, dl, db]))
    n = np.cross(p[1] - p[0], p[2] - p[0])
    norm = float(np.linalg.norm(n))
    if norm < 1e-9:
        return None
    return n / norm


def plane_normal(points: np.ndarray) -> np.ndarray | None:
    """Least-squares plane normal of (N, 3) points; None when they do not span a plane."""
    if len(points) < 10:
        return None
    c = points - points.mean(axis=0)
    _, s, vt = np.linalg.svd(c, full_matrices=False)
    if s[1] < 1e-6 or s[1] < 0.05 * s[0]:
        return None
    return vt[2]


def orient_yaw(normal: np.ndarray | None, position: np.ndarray, camera: np.ndarray) -> float:
    """Map-frame yaw of a normal's horizontal part, turned toward the camera side.

    Falls back to the direction from the object to the camera when the normal is missing or
    nearly vertical (a floor or ceiling patch).
    """
    to_cam = camera[:2] - position[:2]
    if normal is not None:
        nh = normal[:2]
        if np.linalg.norm(nh) > 0.3 * np.linalg.norm(normal):
            if float(nh @ to_cam) < 0.0:
                nh = -nh
            return math.atan2(float(nh[1]), float(nh[0]))
    return math.atan2(float(to_cam[1]), float(to_cam[0]))


def approach_pose(position: tuple[float, float, float] | np.ndarray, normal_yaw: float, distance: float) -> Pose2D:
    """The pose ``distance`` metres in front of an object along its normal, facing the object."""
    x = float(position[0]) + distance * math.cos(normal_yaw)
    y = float(position[1]) + distance * math.sin(normal_yaw)
    return Pose2D(x, y, wrap_angle(normal_yaw + math.pi))


# ----------------------------------------------------------------------------------------------
# Filtering
# ----------------------------------------------------------------------------------------------


def _in_range(value: float, rng: Range | None) -> bool:
    return rng is None or rng[0] < value < rng[1]


def filter_detection(det: Detection, frame: CameraFrame, config: FilterConfig) -> tuple[Observation | None, str]:
    """Filter one detection and place it in 3D.

    Args:
        det: the detection.
        frame: the frame it came from.
        config: filter settings.

    Returns:
        (observation, "") when kept, else (None, reason) with reason one of ``label``,
        ``confidence``, ``depth``, ``width``, ``height``.
    """
    filt = config.categories.get(det.label)
    category = DETECTOR_LABELS.get(det.label)
    if filt is None or category is None:
        return None, "label"
    if det.confidence < filt.min_confidence:
        return None, "confidence"
    vs, us, ds = object_pixels(frame, det, config)
    if len(ds) < config.min_valid_pixels:
        return None, "depth"
    depth = float(np.median(ds))
    points = _object_points(frame, us, vs, ds, config) if det.mask is not None else None
    uc, vc = det.center
    camera = frame.world_T_cam[:3, 3]
    # The object's surface plane: (normal, point) or None.
    plane: tuple[np.ndarray, np.ndarray] | None = None
    # The depth the object's plane is looked for at. A box without a mask over an open doorway
    # holds mostly the room behind it (its central half can be 5 m past the door): the wall the
    # door is set in, just beside the box, gives the depth instead.
    ref_depth = float(np.percentile(ds, 25))
    if det.mask is None and filt.plane_source == "surround":
        wall = surround_depth(frame, det, config)
        if wall is not None and wall < ref_depth:
            ref_depth = wall
    if filt.plane_source == "surround":
        plane = ransac_plane(surround_points(frame, det, ref_depth, config))
    else:
        # Keep the offset inside small boxes (far objects); the paper's 20 px is for 1280x720.
        off = min(config.normal_offset_px, 0.4 * det.width_px, 0.4 * det.height_px)
        if off >= 2.0:
            n = cross_product_normal(frame, uc, vc, off, det.mask, config)
            dc = _local_depth(frame, uc, vc, det.mask, config)
            if n is not None and dc is not None:
                plane = (n, unproject_pixels(frame, np.array([uc]), np.array([vc]), np.array([dc]))[0])
    if plane is None and filt.normal_mode == "surface":
        plane = ransac_plane(_object_points(frame, us, vs, ds, config))
    if det.mask is None and plane is not None and filt.plane_source == "surround":
        depth = ref_depth  # the fallbacks below (size without a plane, plane check) use the wall's depth
    size = metric_size(frame, det, depth, points, plane)
    if not _in_range(size[0], filt.width):
        return None, "width"
    if not _in_range(size[1], filt.height):
        return None, "height"
    position = None
    if plane is not None:
        position = ray_plane_point(frame, uc, vc, *plane)
        if position is not None:
            d_int = float((position - camera) @ frame.world_T_cam[:3, 2])
            if abs(d_int - depth) > max(1.0, 0.3 * depth):
                position = None  # the plane is not this object's: fall back to its median depth
    if position is None:
        position = unproject_pixels(frame, np.array([uc]), np.array([vc]), np.array([depth]))[0]
    if filt.center_offset > 0:
        ray = position - camera
        ray[2] = 0.0
        position = position + filt.center_offset * ray / max(float(np.linalg.norm(ray)), 1e-9)
    normal = plane[0] if (plane is not None and filt.normal_mode == "surface") else None
    yaw = orient_yaw(normal, position, camera)
    pos = (float(position[0]), float(position[1]), float(position[2]))
    return (
        Observation(
            label=det.label,
            category=category,
            position=pos,
            normal_yaw=yaw,
            size=size,
            confidence=det.confidence,
            stamp=frame.stamp,
            source_id=det.source_id,
            approach=approach_pose(pos, yaw, filt.approach_distance),
            floor=frame.floor,
        ),
        "",
    )


def filter_detections(detections: list[Detection], frame: CameraFrame, config: FilterConfig) -> list[Observation]:
    """:func:`filter_detection` over a frame's detections, keeping the survivors."""
    out = []
    for det in detections:
        obs, _ = filter_detection(det, frame, config)
        if obs is not None:
            out.append(obs)
    return out
