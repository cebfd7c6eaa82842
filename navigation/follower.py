"""Pure-pursuit ("carrot") path follower for a holonomic base, with velocity and acceleration limits.

The carrot is the point ``lookahead`` metres further along the path than the robot's projection
onto it. The base translates straight at the carrot (holonomic: no turning needed to move) while
yawing to face its direction of travel, so the forward camera looks where the robot goes. Speed
ramps down near the end of the path so the robot stops at it (v <= sqrt(2 a d)).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from reasonnav.types import Pose2D, wrap_angle


class FollowerError(ValueError):
    """Bad follower configuration or path."""


@dataclass
class FollowerConfig:
    """Path-follower settings.

    Attributes:
        lookahead: metres from the robot's projection on the path to the carrot.
        max_speed: m/s translational speed limit.
        max_accel: m/s^2 translational acceleration limit (also the stopping deceleration).
        max_yaw_rate: rad/s.
        max_yaw_accel: rad/s^2.
        yaw_gain: 1/s proportional gain on the heading error.
        face_motion: yaw to face the direction of travel while moving.
        goal_tolerance: metres; the path is done once the robot is this close to its end.
        min_speed: m/s floor on the ramped-down speed so the robot does not creep forever.
    """

    lookahead: float = 0.6
    max_speed: float = 0.6
    max_accel: float = 0.8
    max_yaw_rate: float = 1.2
    max_yaw_accel: float = 3.0
    yaw_gain: float = 2.0
    face_motion: bool = True
    goal_tolerance: float = 0.1
    min_speed: float = 0.05


class PathFollower:
    """Follows a map-frame (x, y) path and produces body-frame velocity commands.

    Args:
        config: follower settings.
    """

    def __init__(self, config: FollowerConfig | None = None) -> None:
        self.config = config or FollowerConfig()
        c = self.config
        if min(c.lookahead, c.max_speed, c.max_accel, c.max_yaw_rate, c.max_yaw_accel, c.goal_tolerance) <= 0:
            raise FollowerError(f"follower limits and lookahead must be > 0: {c}")
        self._path = np.zeros((0, 2))
        self._cum = np.zeros(0)
        self._progress = 0.0
        self._vel = np.zeros(2)  # last commanded map-frame linear velocity, m/s
        self._wz = 0.0
        self._done = True
        self._tolerance = c.goal_tolerance

    @property
    def done(self) -> bool:
        """True once the robot reached the end of the path (or there is no path)."""
        return self._done

    @property
    def path(self) -> list[tuple[float, float]]:
        """The path being followed, (x, y) metres."""
        return [(float(x), float(y)) for x, y in self._path]

    def set_path(self, path: Sequence[Sequence[float]], tolerance: float | None = None) -> None:
        """Start following a new path; keeps the current velocity (smooth replanning).

        Args:
            path: (x, y) metres, from (near) the robot to the goal.
            tolerance: metres; overrides ``config.goal_tolerance`` for this path.

        Raises:
            FollowerError: on an empty or malformed path.
        """
        arr = np.asarray(path, dtype=np.float64)
        if arr.ndim != 2 or arr.shape[0] == 0 or arr.shape[1] != 2 or not np.isfinite(arr).all():
            raise FollowerError(f"path must be a non-empty list of finite (x, y) points, got shape {arr.shape}")
        self._path = arr
        seg = np.hypot(*np.diff(arr, axis=0).T) if len(arr) > 1 else np.zeros(0)
        self._cum = np.concatenate(([0.0], np.cumsum(seg)))
        self._progress = 0.0
        self._tolerance = self.config.goal_tolerance if tolerance is None else max(tolerance, 1e-3)
        self._done = False

    def clear(self) -> None:
        """Drop the path and forget the velocity state (the base is stopped)."""
        self._path = np.zeros((0, 2))
        self._cum = np.zeros(0)
        self._vel = np.zeros(2)
        self._wz = 0.0
        self._done = True

    def remaining(self, pose: Pose2D) -> float:
        """Metres of path left from the robot's projection to the end (0 with no path)."""
        if len(self._path) == 0:
            return 0.0
        s = self._project(np.array([pose.x, pose.y]))
        return float(self._cum[-1] - s)

    def command(self, pose: Pose2D, dt: float) -> tuple[float, float, float]:
        """One control step.

        Args:
            pose: the robot's map-frame pose.
            dt: seconds since the last command (for the acceleration limits).

        Returns:
            (vx, vy, wz): body-frame velocities, m/s forward, m/s left, rad/s counter-clockwise.
        """
        c = self.config
        dt = float(min(max(dt, 1e-3), 0.5))
        if self._done or len(self._path) == 0:
            return self._ramp_to(np.zeros(2), None, pose, dt)
        pos = np.array([pose.x, pose.y])
        goal = self._path[-1]
        to_goal = float(np.hypot(*(goal - pos)))
        if to_goal <= self._tolerance:
            self._done = True
            return self._ramp_to(np.zeros(2), None, pose, dt)

        s = self._project(pos)
        carrot = self._point_at(s + c.lookahead)
        direction = carrot - pos
        dist = float(np.hypot(*direction))
        if dist < 1e-6:
            direction, dist = goal - pos, to_goal
        remaining = max(float(self._cum[-1] - s), to_goal)
        speed = min(c.max_speed, math.sqrt(2.0 * c.max_accel * max(remaining - 0.5 * self._tolerance, 0.0)))
        speed = max(speed, c.min_speed)
        desired = direction / dist * speed
        heading = math.atan2(direction[1], direction[0]) if c.face_motion else None
        return self._ramp_to(desired, heading, pose, dt)

    # -- internals ------------------------------------------------------------------------
    def _ramp_to(
        self, desired: np.ndarray, heading: float | None, pose: Pose2D, dt: float
    ) -> tuple[float, float, float]:
        c = self.config
        dv = desired - self._vel
        n = float(np.hypot(*dv))
        if n > c.max_accel * dt:
            dv *= c.max_accel * dt / n
        self._vel = self._vel + dv
        wz_des = 0.0 if heading is None else c.yaw_gain * wrap_angle(heading - pose.yaw)
        wz_des = float(np.clip(wz_des, -c.max_yaw_rate, c.max_yaw_rate))
        dw = float(np.clip(wz_des - self._wz, -c.max_yaw_accel * dt, c.max_yaw_accel * dt))
        self._wz += dw
        ct, st = math.cos(pose.yaw), math.sin(pose.yaw)
        vx = ct * self._vel[0] + st * self._vel[1]
        vy = -st * self._vel[0] + ct * self._vel[1]
        return float(vx), float(vy), float(self._wz)

    def _project(self, pos: np.ndarray) -> float:
        """Arc length of the closest path point, searched forward from the last progress."""
        path = self._path
        if len(path) == 1:
            return 0.0
        # Only look a little behind and a few metres ahead so a looping path cannot jump.
        lo = int(np.searchsorted(self._cum, self._progress - 0.5, side="left"))
        hi = int(np.searchsorted(self._cum, self._progress + 3.0 + self.config.lookahead, side="right"))
        lo = max(0, min(lo, len(path) - 2))
        hi = max(lo + 2, min(hi + 1, len(path)))
        a = path[lo : hi - 1]
        b = path[lo + 1 : hi]
        ab = b - a
        l2 = np.maximum((ab**2).sum(axis=1), 1e-12)
        t = np.clip(((pos - a) * ab).sum(axis=1) / l2, 0.0, 1.0)
        proj = a + t[:, None] * ab
        d2 = ((proj - pos) ** 2).sum(axis=1)
        k = int(np.argmin(d2))
        s = float(self._cum[lo + k] + t[k] * math.sqrt(l2[k]))
        self._progress = max(self._progress, s)
        return self._progress

    def _point_at(self, s: float) -> np.ndarray:
        if s >= self._cum[-1]:
            return self._path[-1].copy()
        i = int(np.searchsorted(self._cum, s, side="right")) - 1
        i = min(max(i, 0), len(self._path) - 2)
        seg = self._cum[i + 1] - self._cum[i]
        f = (s - self._cum[i]) / seg if seg > 0 else 0.0
        return self._path[i] + f * (self._path[i + 1] - self._path[i])
