"""2D lidar SLAM for the low-level stream: scan matching, a keyframe pose graph, loop closures.

The paper's robot runs SLAM Toolbox. This module is our simulated robot's equivalent, fed with the
robot's own noisy odometry and lidar scans only (never the simulator's truth):

- **Front end** (every scan, at the lidar rate): the odometry increment since the last scan
  predicts the pose; point-to-line ICP of the scan's returns against a local map (the returns of
  the last ``local_keyframes`` keyframes, placed at their current estimates, with normals) corrects
  it. The two are weighed by their covariances: the odometry's from its stated noise model
  (``SlamConfig.odom_noise``, what a real base publishes with its odometry), the match's from its
  residuals' information. So a bare corridor, which leaves the match free along it, keeps the
  odometry's value there, and very good odometry is not overridden by a worse match.
- **Keyframes**: every ``keyframe_distance`` metres or ``keyframe_angle`` radians the scan becomes a
  keyframe, a node of the pose graph, linked to the previous keyframe by the front end's relative
  pose, with the covariance of the odometry since the last keyframe fused with the match's.
- **Loop closures**: a new keyframe is matched against earlier keyframes near its estimate (not its
  recent chain); an ICP result with enough inliers, a small residual and enough information in
  every direction is checked against the pose graph (chi-square gate on its disagreement with the
  graph's estimate, weighed by gtsam's marginal covariance of the two keyframes) and then adds a
  loop edge with the match's covariance.
- **Back end**: the pose graph (SE(2) ``BetweenFactorPose2`` edges) is
  optimised with gtsam's Levenberg-Marquardt after each loop closure; when keyframes move by more
  than ``rebuild_shift`` metres the occupancy map is rebuilt from every keyframe's scan at its
  corrected pose (:meth:`OccupancyMapper.integrate` with a pose), and listeners are told the new
  keyframe poses (the landmark memory bank re-places landmarks anchored to keyframes).
- **Standing still**: a scan taken with no odometry change since the last (the robot reads a
  plate, talks or waits) keeps the last estimate without matching (``SlamStats.still_scans``): no
  odometry noise accrued, and it sees what the last scan saw.

A floor change starts a new map and graph (:meth:`Slam2D.reset`); the pose estimate carries on.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from reasonnav.navigation.mapping import OccupancyMapper
from reasonnav.types import LaserScan, Pose2D, wrap_angle

#: Odometry change (metres, metres, radians) below which the robot has not moved since the last scan.
STILL = 1e-9


class SlamError(ValueError):
    """Bad SLAM configuration."""


@dataclass
class SlamConfig:
    """SLAM settings (SLAM Toolbox's defaults where it has an equivalent).

    Attributes:
        keyframe_distance: metres driven between keyframes (slam_toolbox minimum_travel_distance 0.5).
        keyframe_angle: radians turned between keyframes (slam_toolbox minimum_travel_heading 0.5).
        local_keyframes: recent keyframes whose returns form the front end's local map.
        point_stride: use every n-th lidar return for matching.
        icp_iterations: Gauss-Newton iterations per match.
        icp_max_dist: metres; correspondences farther apart are ignored (front end).
        sigma_point: metres, noise of one point-to-line residual (weights the residuals).
        normal_compat: cosine; a correspondence counts only when the scan point's own normal (from its
            scan neighbours, oriented towards the lidar) and the map point's agree this well (0.96:
            16 deg). Nearest-neighbour pairs across a corner, from the far side of a thin wall or onto a
            map point whose normal is tilted by a neighbourhood that spans two walls are model errors:
            on noise-free scans against a map built at the true poses they gave the match a heading
            error of 2.7e-4 rad (std) with a bias of +1.8e-5 rad per match on the generated building's
            route, which the keyframe chain accumulates. 0: off.
        icp_tukey: metres; from the third Gauss-Newton step on, residuals are weighted by Tukey's
            biweight with this cut-off (0 beyond it) instead of a Huber loss, so correspondences onto
            another surface (a wall seen beyond the local map's end matched to a parallel face, a door
            leaf) stop pulling once the match has converged. With ``normal_compat`` and the normals'
            line check (:func:`scan_features`) the heading error above fell to 2.4e-5 rad (std) with a
            bias of 1.3e-6 rad (noise-free); with 5 mm range noise it is 1.7e-4 rad (std; 4.7e-4 with the
            old matcher), bias 4.4e-6 (1.9e-5 before). 0: Huber throughout.
        icp_info_scale: the scan match's information (J^T W J of its residuals) is multiplied by this
            before it is weighed against the odometry: neighbouring residuals are correlated (one
            wall, one normal), so the raw sum is far more confident than the match is (measured on
            the hospital with the old Huber-only matcher: along a corridor the match erred 4 mm per
            0.5 m where odometry errs 0.6 mm, so 1 was right then). With ``normal_compat`` and
            ``icp_tukey`` the match is better than its ``sigma_point`` information states: on recorded
            drives (5 mm lidar noise, map at the true poses, guess 1 cm / 2 mrad off) its mean
            chi-square against that information is 0.24 (hospital) / 0.20 (generated building) where 3
            would be calibrated, heading error std 1.9e-4 / 1.7e-4 rad against 8.8e-4 / 8.4e-4 stated.
            4 is the conservative end of that (cross-corridor 4-5x, heading about 20x; mean chi-square
            then 0.95 / 0.81, 0.03 % / 0.1 % of matches beyond the 99 % bound), since consecutive scans'
            errors are correlated.
            0 turns the scans off in the front end (dead reckoning; loop closures still correct).
        odom_noise: the odometry's stated noise model, the std of one increment: (metres per metre
            driven, radians per radian turned, radians of heading drift per metre). A real base
            publishes this as its ``nav_msgs/Odometry`` covariance; the simulated robot passes its
            ``SimConfig.odom_*`` (:meth:`SlamConfig.for_odometry`).
        odom_slip: (wheel-slip events per metre, largest over-count fraction) of the same model.
        odom_noise_scale: the stated model's stds are multiplied by this (error it does not state).
        prior_trans: metres, smallest std of a scan's odometry prior (a robot standing still).
        prior_rot: radians, the same for heading.
        loop_search_radius: metres; earlier keyframes this close to a new keyframe are tried.
        loop_min_separation: keyframes; candidates must be at least this many keyframes back.
        loop_max_dist: metres, correspondence distance of the loop-closure match (drift to absorb).
        loop_min_inliers: fraction of points within ``loop_inlier_dist`` for a loop to be accepted.
        loop_inlier_dist: metres.
        loop_max_rmse: metres; accepted loop matches have a residual RMSE below this.
        loop_every: seconds of robot time between loop-closure attempts.
        loop_min_information: smallest eigenvalue (1/m^2) of a loop match's translational information
            for it to be accepted; below it the scan constrains some direction too little (a bare
            corridor) and the match may have slid along it. 5e4 is about 20 points of wall
            (at sigma_point 0.02 m) facing that direction.
        loop_search_window: metres either way of the coarse search when ICP from the estimate fails.
        loop_search_step: metres, its grid step.
        loop_search_angle: radians either way of its heading search (five headings).
        odom_sigma: (metres, metres, radians) smallest std of a keyframe-to-keyframe edge (its
            covariance is the odometry accumulated since the last keyframe fused with the scan match).
        loop_sigma: (metres, metres, radians) added to a loop match's own std (from its information).
        loop_gate: chi-square (3 degrees of freedom) bound on a loop match's disagreement with the
            pose graph, weighed by the graph's covariance of the two keyframes' relative pose
            (gtsam marginals) and the match's: a closure the odometry chain cannot have drifted
            to is false (16.3: 99.9 %). Counted as ``gated_loops``.
        loop_huber: Huber threshold (in stds) of loop edges in the optimisation; 0: plain Gaussian
            (the gate already rejects outliers, and a Huber loss would let a true closure after a long
            unexplored stretch, many of its own stds from the drifted chain, pull only weakly).
        rebuild_shift: metres; the map is rebuilt when an optimisation moves a keyframe this far.
    """

    keyframe_distance: float = 0.5
    keyframe_angle: float = 0.5
    local_keyframes: int = 12
    point_stride: int = 2
    icp_iterations: int = 8
    icp_max_dist: float = 0.3
    sigma_point: float = 0.02
    normal_compat: float = 0.96
    icp_tukey: float = 0.03
    icp_info_scale: float = 4.0
    odom_noise: tuple[float, float, float] = (0.005, 0.005, 0.001)
    odom_slip: tuple[float, float] = (0.0, 0.0)
    odom_noise_scale: float = 2.0
    prior_trans: float = 2e-4
    prior_rot: float = 1e-4
    loop_search_radius: float = 3.0
    loop_min_separation: int = 30
    loop_max_dist: float = 0.6
    loop_min_inliers: float = 0.6
    loop_inlier_dist: float = 0.08
    loop_max_rmse: float = 0.04
    loop_every: float = 1.0
    loop_min_information: float = 5e4
    loop_search_window: float = 0.8
    loop_search_step: float = 0.2
    loop_search_angle: float = 0.06
    odom_sigma: tuple[float, float, float] = (0.0005, 0.0005, 0.0002)
    loop_sigma: tuple[float, float, float] = (0.01, 0.01, 0.003)
    loop_gate: float = 16.3
    loop_huber: float = 0.0
    rebuild_shift: float = 0.03

    @classmethod
    def for_odometry(cls, trans: float, rot: float, drift: float, slip_rate: float = 0.0, slip_frac: float = 0.0,
                     **overrides: object) -> SlamConfig:
        """Settings for an odometry with this stated noise model (``SimConfig.odom_*``)."""
        return cls(odom_noise=(trans, rot, drift), odom_slip=(slip_rate, slip_frac), **overrides)

    def odometry_cov(self, inc: np.ndarray) -> np.ndarray:
        """3x3 covariance (robot frame of the increment's start) of an odometry increment (x, y, yaw)."""
        tr, rot, drift = self.odom_noise
        rate, frac = self.odom_slip
        k = self.odom_noise_scale**2
        d = math.hypot(inc[0], inc[1])
        # Slip over-counts the motion by up to ``frac`` (uniform) in ``rate`` events per metre.
        var_t = k * ((tr * d) ** 2 + rate * d * (frac * d) ** 2 / 3.0) + self.prior_trans**2
        var_r = k * (rot * abs(inc[2]) + drift * d) ** 2 + self.prior_rot**2
        return np.diag([var_t, var_t, var_r])

    def validate(self) -> None:
        """Raise :class:`SlamError` naming the first bad field."""
        for name in ("keyframe_distance", "keyframe_angle", "icp_max_dist", "sigma_point", "prior_trans",
                     "prior_rot", "loop_search_radius", "loop_max_dist", "loop_inlier_dist", "loop_max_rmse"):
            if not getattr(self, name) > 0:
                raise SlamError(f"SlamConfig.{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("local_keyframes", "point_stride", "icp_iterations"):
            if int(getattr(self, name)) < 1:
                raise SlamError(f"SlamConfig.{name} must be >= 1, got {getattr(self, name)!r}")
        if not 0 <= self.normal_compat < 1:
            raise SlamError(f"SlamConfig.normal_compat must be in [0, 1), got {self.normal_compat!r}")
        for name in ("icp_info_scale", "odom_noise_scale", "loop_gate", "loop_huber", "icp_tukey"):
            if not getattr(self, name) >= 0:
                raise SlamError(f"SlamConfig.{name} must be >= 0, got {getattr(self, name)!r}")
        if min(self.odom_noise) < 0 or min(self.odom_slip) < 0:
            raise SlamError(f"SlamConfig.odom_noise / odom_slip must be >= 0, got {self.odom_noise} / {self.odom_slip}")


# -- SE(2) helpers ---------------------------------------------------------------------------

def _rot3(yaw: float) -> np.ndarray:
    """3x3 block diag(R(yaw), 1): an (x, y, yaw) vector or covariance from a body frame to the map."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pose composition a (+) b of poses (x, y, yaw)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return np.array([a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], wrap_angle(a[2] + b[2])])


def between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Relative pose a^-1 (+) b: b in a's frame."""
    c, s = math.cos(a[2]), math.sin(a[2])
    dx, dy = b[0] - a[0], b[1] - a[1]
    return np.array([c * dx + s * dy, -s * dx + c * dy, wrap_angle(b[2] - a[2])])


def transform_points(pose: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Points (N, 2) in the frame of ``pose`` into the map frame."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return np.column_stack([pose[0] + c * pts[:, 0] - s * pts[:, 1], pose[1] + s * pts[:, 0] + c * pts[:, 1]])


def scan_points(scan: LaserScan, stride: int = 1) -> np.ndarray:
    """Returns of a scan as (N, 2) points in the robot frame (rays without a return dropped)."""
    r = np.asarray(scan.ranges, dtype=np.float64).reshape(-1)
    ang = scan.angle_min + scan.angle_increment * np.arange(r.size)
    ok = np.isfinite(r) & (r > 0.05) & (r < scan.range_max * 0.995)
    idx = np.flatnonzero(ok)[::stride]
    return np.column_stack([r[idx] * np.cos(ang[idx]), r[idx] * np.sin(ang[idx])])


def point_normals(pts: np.ndarray, k: int = 6, max_dev: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals of points by PCA over their k nearest neighbours, and a flatness mask.

    Args:
        pts: (N, 2) points.
        k: neighbours per point (itself included).
        max_dev: metres; when given, a neighbourhood is line-like only if every neighbour also lies
            within this distance of the fitted line (one that reaches round a corner or onto another
            wall tilts the normal while its eigenvalue ratio can still look flat).
    """
    n = len(pts)
    if n < 3:
        return np.zeros((n, 2)), np.zeros(n, dtype=bool)
    kk = min(k, n)
    _, nn = cKDTree(pts).query(pts, k=kk)
    nb = pts[nn]  # (n, k, 2)
    d = nb - nb.mean(axis=1, keepdims=True)
    # The 2x2 covariance's eigen-decomposition in closed form (a batched eigh costs several times more).
    a = np.einsum("nk,nk->n", d[:, :, 0], d[:, :, 0]) / kk
    b = np.einsum("nk,nk->n", d[:, :, 0], d[:, :, 1]) / kk
    c = np.einsum("nk,nk->n", d[:, :, 1], d[:, :, 1]) / kk
    mid, rad = (a + c) / 2.0, np.hypot((a - c) / 2.0, b)
    phi = 0.5 * np.arctan2(2.0 * b, a - c)  # the major axis (the line's direction)
    normals = np.column_stack([-np.sin(phi), np.cos(phi)])  # the smallest eigenvalue's vector
    flat = mid - rad < 0.2 * np.maximum(mid + rad, 1e-12)  # line-like neighbourhood
    if max_dev is not None:
        flat &= np.abs(np.einsum("nki,ni->nk", d, normals)).max(axis=1) < max_dev
    return normals, flat


def scan_features(scan: LaserScan, stride: int = 1, max_dev: float | None = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """A scan's line-like returns (robot frame) with unit normals oriented towards the lidar.

    Returns whose neighbourhood is not line-like (corners, clutter; see :func:`point_normals`,
    ``max_dev`` metres, 10 standard deviations of the simulated lidar's range noise) are dropped; then
    every ``stride``-th return is kept.

    Returns:
        (points (N, 2), normals (N, 2)).
    """
    pts = scan_points(scan, 1)
    normals, flat = point_normals(pts, max_dev=max_dev)
    pts, normals = pts[flat], normals[flat]
    # The lidar (the frame's origin) sees a surface from its front: orient each normal towards it, so
    # the two faces of a thin wall are told apart.
    flip = np.einsum("ij,ij->i", normals, pts) > 0
    normals[flip] *= -1.0
    return pts[::stride], normals[::stride]


@dataclass
class MatchResult:
    """An ICP result.

    Attributes:
        pose: matched pose (x, y, yaw) in the map frame.
        inliers: fraction of scan points with a correspondence within the inlier distance.
        rmse: metres, RMSE of the inliers' point-to-line residuals.
        points: scan points used.
        info: 3x3 information (J^T W J) of the scan residuals at the last step, prior excluded: its
            smallest translational eigenvalue is small where the geometry leaves a direction free
            (a bare corridor).
    """

    pose: np.ndarray
    inliers: float
    rmse: float
    points: int
    info: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))


class LocalMap:
    """Points with normals in the map frame and a KD-tree over them (a matching target)."""

    def __init__(self, pts: np.ndarray, normals: np.ndarray) -> None:
        self.pts = pts
        self.normals = normals
        self.tree = cKDTree(pts) if len(pts) else None

    def match(self, pts: np.ndarray, guess: np.ndarray, max_dist: float, iterations: int, sigma: float,
              prior: np.ndarray | None = None, inlier_dist: float = 0.05, scale: float = 1.0,
              normals: np.ndarray | None = None, compat: float = 0.0, tukey: float = 0.0) -> MatchResult:
        """Point-to-line ICP of robot-frame ``pts`` from ``guess`` (Gauss-Newton, Huber weights).

        Args:
            pts: (N, 2) scan points in the robot frame.
            guess: initial pose (x, y, yaw).
            max_dist: metres; farther correspondences are ignored.
            iterations: Gauss-Newton steps.
            sigma: metres, residual noise.
            prior: 3x3 information of a prior towards ``guess`` (None: no prior).
            inlier_dist: metres, for the inlier fraction reported.
            scale: the residuals' information is multiplied by this against the prior's.
            normals: (N, 2) robot-frame normals of ``pts`` oriented towards the lidar
                (:func:`scan_features`); with ``compat`` > 0 a pair counts only when this normal and the
                map point's (both oriented) have a dot product above ``compat``.
            compat: cosine threshold of that check (0: off).
            tukey: metres; from the third step on, Tukey biweight weights with this cut-off replace
                the Huber weights (0: Huber throughout).

        Returns:
            The match (the guess itself when there is nothing to match).
        """
        x = np.array(guess, dtype=float)
        if self.tree is None or len(pts) < 10:
            return MatchResult(x, 0.0, math.inf, len(pts))
        w_pt = 1.0 / sigma**2
        huber = 2.0 * sigma
        use_compat = normals is not None and compat > 0
        info = np.zeros((3, 3))
        for it in range(iterations):
            world = transform_points(x, pts)
            dist, idx = self.tree.query(world, distance_upper_bound=max_dist if it < 2 else max(max_dist * 0.5, 0.1))
            ok = np.isfinite(dist)
            c, s = math.cos(x[2]), math.sin(x[2])
            if use_compat:
                nw = np.column_stack([c * normals[:, 0] - s * normals[:, 1], s * normals[:, 0] + c * normals[:, 1]])
                ok &= np.einsum("ij,ij->i", nw, self.normals[np.minimum(idx, len(self.pts) - 1)]) > compat
            if ok.sum() < 10:
                break
            q, n, p, wp = self.pts[idx[ok]], self.normals[idx[ok]], pts[ok], world[ok]
            r = np.einsum("ij,ij->i", n, wp - q)
            # d(world)/d(yaw) = R' p
            dpx = -s * p[:, 0] - c * p[:, 1]
            dpy = c * p[:, 0] - s * p[:, 1]
            J = np.column_stack([n[:, 0], n[:, 1], n[:, 0] * dpx + n[:, 1] * dpy])
            a = np.abs(r)
            if tukey > 0 and it >= 2:
                w = np.where(a < tukey, (1.0 - (a / tukey) ** 2) ** 2, 0.0) * w_pt
                if int((w > 0).sum()) < 10:
                    break
            else:
                w = np.where(a <= huber, 1.0, huber / np.maximum(a, 1e-12)) * w_pt
            H = (J * w[:, None]).T @ J
            info = H
            g = (J * w[:, None]).T @ r
            if scale != 1.0:
                H, g = H * scale, g * scale
            if prior is not None:
                e = x - guess
                e[2] = wrap_angle(e[2])
                H = H + prior
                g = g + prior @ e
            try:
                dx = -np.linalg.solve(H + np.eye(3) * 1e-6, g)
            except np.linalg.LinAlgError:
                break
            x = x + dx
            x[2] = wrap_angle(x[2])
            if abs(dx[0]) + abs(dx[1]) < 1e-4 and abs(dx[2]) < 1e-4 and (tukey <= 0 or it >= 2):
                break
        world = transform_points(x, pts)
        dist, idx = self.tree.query(world, distance_upper_bound=inlier_dist)
        ok = np.isfinite(dist)
        if ok.any():
            r = np.einsum("ij,ij->i", self.normals[idx[ok]], world[ok] - self.pts[idx[ok]])
            rmse = float(np.sqrt(np.mean(r**2)))
        else:
            rmse = math.inf
        return MatchResult(x, float(ok.mean()), rmse, len(pts), info)


@dataclass
class Keyframe:
    """A pose-graph node: a scan and where it was taken.

    Attributes:
        id: index in the graph (per floor: the graph restarts on :meth:`Slam2D.reset`).
        pose: current estimate (x, y, yaw), map frame.
        points: the scan's returns (robot frame), for matching.
        normals: their normals (robot frame).
        scan: the scan itself, to rebuild the map.
        stamp: robot-clock seconds.
    """

    id: int
    pose: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    scan: LaserScan
    stamp: float


@dataclass
class SlamStats:
    """What the SLAM did (for the console summary, result.json and bench tables)."""

    scans: int = 0
    keyframes: int = 0
    loop_attempts: int = 0
    loop_closures: int = 0
    optimisations: int = 0
    map_rebuilds: int = 0
    weak_matches: int = 0
    coarse_searches: int = 0
    degenerate_loops: int = 0
    gated_loops: int = 0
    resets: int = 0
    # Scans taken without any odometry change since the last (the estimate is kept, nothing matched).
    still_scans: int = 0
    # SLAM's own CPU seconds; integrating scans into the map (paid without SLAM too) is cpu_integrate_s.
    cpu_s: float = 0.0
    cpu_match_s: float = 0.0
    cpu_loop_s: float = 0.0
    cpu_rebuild_s: float = 0.0
    cpu_integrate_s: float = 0.0
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """Plain dict (cpu per scan included)."""
        d = {k: v for k, v in self.__dict__.items() if k != "extra"}
        d["cpu_per_scan_ms"] = 1000.0 * self.cpu_s / max(self.scans, 1)  # SLAM's own: map integration excluded
        return d


class Slam2D:
    """Scan matching + keyframe pose graph + loop closures over one :class:`OccupancyMapper`.

    Args:
        mapper: the occupancy map to keep (integrated at the corrected pose; rebuilt on a loop).
        config: settings.
    """

    def __init__(self, mapper: OccupancyMapper, config: SlamConfig | None = None) -> None:
        import gtsam  # noqa: F401  (fail early with an ImportError if the optimiser is missing)

        self.mapper = mapper
        self.config = config or SlamConfig()
        self.config.validate()
        self.stats = SlamStats()
        #: Called with ``{keyframe id: new pose}`` after an optimisation moved keyframes.
        self.listeners: list[Callable[[dict[int, Pose2D]], None]] = []
        self._pose: np.ndarray | None = None
        self._last_odom: np.ndarray | None = None
        self._started = False
        self.reset()
        self._started = True

    # -- state ----------------------------------------------------------------------------
    def reset(self) -> None:
        """A new map and pose graph (a new floor); the pose estimate carries on."""
        self.keyframes: list[Keyframe] = []
        # (i, j, z_ij, is_loop, covariance of z_ij in j's frame)
        self._edges: list[tuple[int, int, np.ndarray, bool, np.ndarray]] = []
        self._acc_cov = np.zeros((3, 3))  # odometry covariance accumulated since the last keyframe
        self._last_info = np.zeros((3, 3))  # the last scan match's (scaled) information, map frame
        self._local: LocalMap | None = None
        self._local_key: tuple[int, int] | None = None
        self._next_loop = -math.inf
        self._loop_pairs: set[tuple[int, int]] = set()
        self.revision = 0
        self.mapper.reset()
        if self._started:
            self.stats.resets += 1

    @property
    def pose(self) -> Pose2D | None:
        """The corrected pose at the last scan (map frame), or None before the first scan."""
        if self._pose is None:
            return None
        return Pose2D(float(self._pose[0]), float(self._pose[1]), float(self._pose[2]))

    def estimate(self, odom: Pose2D) -> Pose2D:
        """The corrected pose now: the last scan's estimate plus the odometry since that scan."""
        if self._pose is None or self._last_odom is None:
            return odom
        inc = between(self._last_odom, np.array(odom.as_tuple()))
        p = compose(self._pose, inc)
        return Pose2D(float(p[0]), float(p[1]), float(p[2]))

    def keyframe_pose(self, kf_id: int) -> Pose2D | None:
        """Current estimate of keyframe ``kf_id``, or None if unknown (e.g. after a reset)."""
        if 0 <= kf_id < len(self.keyframes):
            p = self.keyframes[kf_id].pose
            return Pose2D(float(p[0]), float(p[1]), float(p[2]))
        return None

    def anchor_keyframe(self, xy: tuple[float, float]) -> int | None:
        """The keyframe to anchor a landmark seen now at ``xy`` to: the newest (the robot saw it from there)."""
        return self.keyframes[-1].id if self.keyframes else None

    def nearest_keyframe(self, xy: tuple[float, float]) -> int | None:
        """Id of the keyframe nearest to a map-frame point (landmark anchoring), or None."""
        if not self.keyframes:
            return None
        poses = np.array([k.pose[:2] for k in self.keyframes])
        return int(np.argmin(np.hypot(poses[:, 0] - xy[0], poses[:, 1] - xy[1])))

    # -- processing -----------------------------------------------------------------------
    def update(self, scan: LaserScan, odom: Pose2D) -> Pose2D:
        """Process one scan taken at odometry pose ``odom``; integrate it into the map.

        Args:
            scan: the lidar scan.
            odom: the odometry pose when it was taken.

        Returns:
            The corrected pose (map frame).
        """
        t0 = time.process_time()
        o = np.array(odom.as_tuple(), dtype=float)
        if self._pose is None:
            inc = np.zeros(3)
            pred = o.copy()
        else:
            inc = between(self._last_odom, o)
            pred = compose(self._pose, inc)
        still = bool(self.keyframes) and self._pose is not None and not np.any(np.abs(inc) > STILL)
        if still:
            # The robot has not moved since the last scan (it reads, talks, waits): no odometry
            # noise has accrued, and this scan sees what the last one saw, so the last estimate
            # stands; no keyframe is due, as none was at this pose.
            self.stats.still_scans += 1
            pose, feats = self._pose, None
        else:
            pose, feats = self._match(scan, inc, pred, o)
        t1 = time.process_time()
        self.stats.cpu_match_s += t1 - t0
        self._pose, self._last_odom = pose, o
        if feats is not None and self._need_keyframe(pose):
            self._add_keyframe(pose, *feats, scan)
        p2 = Pose2D(float(pose[0]), float(pose[1]), float(pose[2]))
        t2 = time.process_time()
        self.mapper.integrate(scan, p2)  # raw odometry mapping pays this too
        t3 = time.process_time()
        self.stats.cpu_integrate_s += t3 - t2
        self.stats.scans += 1
        self.stats.cpu_s += (t3 - t0) - (t3 - t2)
        return p2

    def _match(self, scan: LaserScan, inc: np.ndarray, pred: np.ndarray, o: np.ndarray
               ) -> tuple[np.ndarray, tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]]:
        """The front end: the predicted pose corrected by matching the scan against the local map.

        Returns:
            (pose, (the scan's features, the strided ones matched)): a keyframe keeps both.
        """
        cfg = self.config
        # The odometry increment's covariance (its stated model), into the map frame as a prior.
        cov = cfg.odometry_cov(inc)
        R = _rot3(self._pose[2] if self._pose is not None else o[2])
        self._acc_cov = self._acc_cov + cov  # translation noise is isotropic: the frame does not matter
        feats = scan_features(scan, 1)  # line-like returns with oriented normals (the keyframe's, if one)
        pts, nrm = feats[0][:: cfg.point_stride], feats[1][:: cfg.point_stride]
        pose = pred
        self._last_info = np.zeros((3, 3))
        if self.keyframes:
            local = self._local_map()
            prior = np.linalg.inv(R @ cov @ R.T)
            m = local.match(pts, pred, cfg.icp_max_dist, cfg.icp_iterations, cfg.sigma_point, prior=prior,
                            scale=cfg.icp_info_scale, normals=nrm, compat=cfg.normal_compat, tukey=cfg.icp_tukey)
            if m.inliers >= 0.3 and np.isfinite(m.rmse):
                pose = m.pose
                self._last_info = m.info * cfg.icp_info_scale
            else:
                self.stats.weak_matches += 1
        return pose, (feats, (pts, nrm))

    def _need_keyframe(self, pose: np.ndarray) -> bool:
        if not self.keyframes:
            return True
        d = between(self.keyframes[-1].pose, pose)
        return math.hypot(d[0], d[1]) >= self.config.keyframe_distance or abs(d[2]) >= self.config.keyframe_angle

    def _add_keyframe(self, pose: np.ndarray, feats: tuple[np.ndarray, np.ndarray],
                      strided: tuple[np.ndarray, np.ndarray], scan: LaserScan) -> None:
        kf = Keyframe(id=len(self.keyframes), pose=pose.copy(), points=feats[0], normals=feats[1], scan=scan,
                      stamp=scan.stamp)
        if self.keyframes:
            prev = self.keyframes[-1]
            # Two estimates of the step: the odometry since the last keyframe and the scan match
            # against the local map (information in the new keyframe's frame); fused, plus a floor.
            B = _rot3(pose[2])
            info = B.T @ self._last_info @ B + np.linalg.inv(self._acc_cov)
            cov = np.linalg.inv(info) + np.diag(np.square(self.config.odom_sigma))
            self._edges.append((prev.id, kf.id, between(prev.pose, pose), False, cov))
        self._acc_cov = np.zeros((3, 3))
        self.keyframes.append(kf)
        self.stats.keyframes += 1
        if scan.stamp >= self._next_loop:
            t0 = time.process_time()
            closed = self._try_loop(kf, *strided)
            self.stats.cpu_loop_s += time.process_time() - t0
            if closed:
                self._optimise()
            self._next_loop = scan.stamp + self.config.loop_every

    def _local_map(self) -> LocalMap:
        n = self.config.local_keyframes
        key = (len(self.keyframes), self.revision)
        if self._local is None or self._local_key != key:
            self._local = self._submap(range(max(0, len(self.keyframes) - n), len(self.keyframes)))
            self._local_key = key
        return self._local

    def _submap(self, ids: range | list[int]) -> LocalMap:
        pts, nrm = [], []
        for i in ids:
            k = self.keyframes[i]
            pts.append(transform_points(k.pose, k.points))
            c, s = math.cos(k.pose[2]), math.sin(k.pose[2])
            nrm.append(np.column_stack([c * k.normals[:, 0] - s * k.normals[:, 1],
                                        s * k.normals[:, 0] + c * k.normals[:, 1]]))
        if not pts:
            return LocalMap(np.zeros((0, 2)), np.zeros((0, 2)))
        return LocalMap(np.concatenate(pts), np.concatenate(nrm))

    def _try_loop(self, kf: Keyframe, pts: np.ndarray, nrm: np.ndarray) -> bool:
        """Match a new keyframe against earlier keyframes near it; add accepted loop edges."""
        cfg = self.config
        last = kf.id - cfg.loop_min_separation
        if last < 0:
            return False
        poses = np.array([k.pose for k in self.keyframes[: last + 1]])
        d = np.hypot(poses[:, 0] - kf.pose[0], poses[:, 1] - kf.pose[1])
        cands = np.flatnonzero(d <= cfg.loop_search_radius)
        if cands.size == 0:
            return False
        j = int(cands[np.argmin(d[cands])])
        self.stats.loop_attempts += 1
        ids = list(range(max(0, j - 3), min(last + 1, j + 4)))
        sub = self._submap(ids)
        feat = {"normals": nrm, "compat": cfg.normal_compat, "tukey": cfg.icp_tukey}
        m = sub.match(pts, kf.pose, cfg.loop_max_dist, cfg.icp_iterations * 2, cfg.sigma_point,
                      inlier_dist=cfg.loop_inlier_dist, **feat)
        if m.inliers < cfg.loop_min_inliers or m.rmse > cfg.loop_max_rmse:
            # ICP from the estimate did not converge: a coarse correlative search over the drift window
            # (fraction of points near a map point), then ICP from its best cell.
            start = self._coarse_search(sub, pts, kf.pose)
            m = sub.match(pts, start, cfg.loop_max_dist, cfg.icp_iterations * 2, cfg.sigma_point,
                          inlier_dist=cfg.loop_inlier_dist, **feat)
            self.stats.coarse_searches += 1
            if m.inliers < cfg.loop_min_inliers or m.rmse > cfg.loop_max_rmse:
                return False
        # A second, tighter pass from the result confirms convergence (not a local minimum far off).
        m2 = sub.match(pts, m.pose, cfg.loop_inlier_dist * 2, cfg.icp_iterations, cfg.sigma_point,
                       inlier_dist=cfg.loop_inlier_dist, **feat)
        if m2.inliers < cfg.loop_min_inliers or np.linalg.norm(m2.pose[:2] - m.pose[:2]) > 0.02:
            return False
        # A corridor leaves the match free along it: such a "closure" can slide anywhere, reject it.
        if float(np.linalg.eigvalsh(m2.info[:2, :2])[0]) < cfg.loop_min_information:
            self.stats.degenerate_loops += 1
            return False
        # The match's covariance (map frame): its scaled information, plus a floor.
        info = m2.info * max(cfg.icp_info_scale, 1e-3)
        Bk = _rot3(m2.pose[2])
        cov_map = np.linalg.inv(info + np.eye(3) * 1e-9) + Bk @ np.diag(np.square(cfg.loop_sigma)) @ Bk.T
        # A closure the pose graph's own uncertainty cannot explain is a false match (a look-alike
        # place): chi-square gate on its disagreement with the graph's estimate.
        if cfg.loop_gate > 0 and not self._consistent(j, kf, m2.pose, cov_map):
            self.stats.gated_loops += 1
            return False
        z = between(self.keyframes[j].pose, m2.pose)
        Bz = _rot3(m2.pose[2])
        # Relative-pose covariance in the later keyframe's frame; the earlier one is held fixed.
        self._edges.append((j, kf.id, z, True, Bz.T @ cov_map @ Bz))
        self._loop_pairs.add((j, kf.id))
        self.stats.loop_closures += 1
        return True

    def _consistent(self, j: int, kf: Keyframe, matched: np.ndarray, cov_match: np.ndarray) -> bool:
        """Whether a loop match of ``kf`` onto keyframe ``j`` agrees with the pose graph (chi-square gate)."""
        import gtsam

        graph, values = self._graph()
        try:
            keys = gtsam.KeyVector()
            keys.append(j)
            keys.append(kf.id)
            joint = gtsam.Marginals(graph, values).jointMarginalCovariance(keys).fullMatrix()
        except RuntimeError:  # an indeterminate graph: no covariance to gate with
            return True
        pj, pi = self.keyframes[j].pose, kf.pose
        Bj, Bi = _rot3(pj[2]), _rot3(pi[2])  # gtsam's tangent space is the pose's own frame
        s_jj, s_ii, s_ji = Bj @ joint[:3, :3] @ Bj.T, Bi @ joint[3:, 3:] @ Bi.T, Bj @ joint[:3, 3:] @ Bi.T
        # The match predicts kf's pose as pj (+) z: its error moves with pj's, lever arm included.
        z = between(pj, matched)
        c, s = math.cos(pj[2]), math.sin(pj[2])
        Jj = np.array([[1.0, 0.0, -(s * z[0] + c * z[1])], [0.0, 1.0, c * z[0] - s * z[1]], [0.0, 0.0, 1.0]])
        cov = Jj @ s_jj @ Jj.T + s_ii - Jj @ s_ji - s_ji.T @ Jj.T + cov_match
        nu = matched - pi
        nu[2] = wrap_angle(nu[2])
        try:
            chi2 = float(nu @ np.linalg.solve(cov, nu))
        except np.linalg.LinAlgError:
            return True
        self.stats.extra["last_loop_chi2"] = round(chi2, 2)
        return chi2 <= self.config.loop_gate

    def _coarse_search(self, sub: LocalMap, pts: np.ndarray, guess: np.ndarray) -> np.ndarray:
        cfg = self.config
        if sub.tree is None:
            return guess
        w, st = cfg.loop_search_window, cfg.loop_search_step
        offs = np.arange(-w, w + 1e-9, st)
        best, best_score = guess, -1.0
        sample = pts[:: max(1, len(pts) // 120)]
        for dth in np.arange(-cfg.loop_search_angle, cfg.loop_search_angle + 1e-9, cfg.loop_search_angle / 2):
            base = transform_points(np.array([0.0, 0.0, guess[2] + dth]), sample)
            for ox in offs:
                for oy in offs:
                    world = base + np.array([guess[0] + ox, guess[1] + oy])
                    d, _ = sub.tree.query(world, distance_upper_bound=st)
                    score = float(np.isfinite(d).mean())
                    if score > best_score:
                        best_score = score
                        best = np.array([guess[0] + ox, guess[1] + oy, wrap_angle(guess[2] + dth)])
        return best

    def _optimise(self) -> None:
        """Optimise the pose graph (gtsam LM); rebuild the map and notify listeners if keyframes moved."""
        import gtsam

        t0 = time.process_time()
        cfg = self.config
        graph, values = self._graph()
        params = gtsam.LevenbergMarquardtParams()
        params.setMaxIterations(20)
        result = gtsam.LevenbergMarquardtOptimizer(graph, values, params).optimize()
        self.stats.optimisations += 1
        moved: dict[int, Pose2D] = {}
        shift = 0.0
        last_old = self.keyframes[-1].pose.copy()
        for k in self.keyframes:
            p = result.atPose2(k.id)
            new = np.array([p.x(), p.y(), p.theta()])
            shift = max(shift, float(np.hypot(*(new[:2] - k.pose[:2]))))
            if np.any(np.abs(new - k.pose) > 1e-6):
                moved[k.id] = Pose2D(float(new[0]), float(new[1]), float(new[2]))
            k.pose = new
        # The current pose moves with the newest keyframe.
        self._pose = compose(self.keyframes[-1].pose, between(last_old, self._pose))
        self.revision += 1
        self.stats.cpu_loop_s += time.process_time() - t0
        if shift >= cfg.rebuild_shift:
            t1 = time.process_time()
            self.rebuild_map()
            self.stats.cpu_rebuild_s += time.process_time() - t1
        if moved:
            for fn in self.listeners:
                fn(moved)

    def _graph(self) -> tuple[object, object]:
        """The pose graph as gtsam factors and the current keyframe poses."""
        import gtsam

        graph = gtsam.NonlinearFactorGraph()
        values = gtsam.Values()
        huber = gtsam.noiseModel.mEstimator.Huber.Create(self.config.loop_huber) if self.config.loop_huber > 0 else None
        k0 = self.keyframes[0].pose
        graph.add(gtsam.PriorFactorPose2(0, gtsam.Pose2(*k0), gtsam.noiseModel.Diagonal.Sigmas(
            np.array([1e-4, 1e-4, 1e-5]))))
        for k in self.keyframes:
            values.insert(k.id, gtsam.Pose2(*k.pose))
        for i, j, z, is_loop, cov in self._edges:
            model = gtsam.noiseModel.Gaussian.Covariance(cov)
            if is_loop and huber is not None:
                model = gtsam.noiseModel.Robust.Create(huber, model)
            graph.add(gtsam.BetweenFactorPose2(i, j, gtsam.Pose2(*z), model))
        return graph, values

    def rebuild_map(self) -> None:
        """Rebuild the occupancy map from every keyframe's scan at its current pose."""
        self.mapper.reset()
        for k in self.keyframes:
            self.mapper.integrate(k.scan, Pose2D(float(k.pose[0]), float(k.pose[1]), float(k.pose[2])))
        self.stats.map_rebuilds += 1

    @property
    def loop_edges(self) -> list[tuple[int, int]]:
        """(earlier keyframe, later keyframe) of every accepted loop closure."""
        return sorted(self._loop_pairs)
