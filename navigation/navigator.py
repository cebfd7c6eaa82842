"""The simulator's "Nav2": plan on the robot's own map, replan, follow, turn to the goal yaw.

One :class:`Navigator` runs one motion at a time (``set_goal`` or ``rotate``), is polled with
``update(pose, grid, now)`` at the control rate and returns body-frame velocity commands. It plans
with the NavFn-style planner on the inflated costmap of the grid it is given, replans every
``replan_period`` seconds and at once when new obstacles block the remaining path, and ends in
FAILED with a reason: "no path", "blocked" (the path got blocked and no new one exists),
"stuck" (commands do not move the robot) or "timeout". Recoveries are the behaviour tree's job.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from reasonnav.navigation.costmap import INSCRIBED, UNKNOWN, inflate
from reasonnav.navigation.follower import FollowerConfig, PathFollower
from reasonnav.navigation.planner import PlannerConfig, PlannerError, plan_path
from reasonnav.types import NavState, NavStatus, OccupancyGrid, Pose2D, wrap_angle


@dataclass
class NavConfig:
    """Navigator settings (Nav2-like defaults).

    Attributes:
        planner: costmap inflation and planner settings.
        follower: path-follower settings.
        replan_period: seconds between periodic replans (Nav2's default BT replans at 1 Hz).
        stuck_time: seconds without ``stuck_distance`` of motion (or ``stuck_angle`` of turning)
            before the motion fails as "stuck" (Nav2's progress checker: 0.5 m in 10 s).
        stuck_distance: metres.
        stuck_angle: radians.
        timeout: seconds a motion may take before it fails as "timeout".
        yaw_tolerance: radians; final heading tolerance.
        yaw_gain: 1/s proportional gain when turning in place.
        max_yaw_rate: rad/s when turning in place.
        max_yaw_accel: rad/s^2 when turning in place.
        block_check_distance: metres of the remaining path checked for new obstacles each update.
    """

    planner: PlannerConfig = field(default_factory=PlannerConfig)
    follower: FollowerConfig = field(default_factory=FollowerConfig)
    replan_period: float = 1.0
    stuck_time: float = 10.0
    stuck_distance: float = 0.25
    stuck_angle: float = 0.3
    timeout: float = 180.0
    yaw_tolerance: float = 0.1
    yaw_gain: float = 2.0
    max_yaw_rate: float = 1.0
    max_yaw_accel: float = 3.0
    block_check_distance: float = 3.0


class NavigatorError(ValueError):
    """Bad goal or rotation request."""


class Navigator:
    """Point-goal navigation and in-place rotation for a holonomic base.

    Args:
        config: navigator settings.
    """

    def __init__(self, config: NavConfig | None = None) -> None:
        self.config = config or NavConfig()
        self._follower = PathFollower(self.config.follower)
        self._state = NavState.IDLE
        self._reason = ""
        self._goal: Pose2D | None = None
        self._tolerance = 0.3
        self._mode = ""  # "path", "yaw" (turn to goal yaw) or "rotate"
        self._started = 0.0
        self._last_plan = -math.inf
        self._last_update: float | None = None
        self._path: list[tuple[float, float]] = []
        self._rotate_total = 0.0
        self._rotate_done = 0.0
        self._last_yaw: float | None = None
        self._anchor: tuple[float, float, float] | None = None  # (x, y, time)
        self._yaw_anchor: tuple[float, float] | None = None  # (accumulated yaw, time)
        self._yaw_accum = 0.0
        self._wz = 0.0

    # -- requests -------------------------------------------------------------------------
    def set_goal(self, goal: Pose2D, tolerance: float, now: float) -> None:
        """Start navigating to ``goal``; pre-empts any running motion.

        Args:
            goal: map-frame pose; a NaN yaw means "any final heading".
            tolerance: metres of position tolerance.
            now: robot-clock seconds.

        Raises:
            NavigatorError: on a non-finite position or a non-positive tolerance.
        """
        if not (math.isfinite(goal.x) and math.isfinite(goal.y)):
            raise NavigatorError(f"goal position must be finite, got {goal}")
        if not tolerance > 0:
            raise NavigatorError(f"tolerance must be > 0 metres, got {tolerance}")
        self._begin(now)
        self._goal = goal
        self._tolerance = float(tolerance)
        self._mode = "path"

    def rotate(self, angle: float, now: float) -> None:
        """Start an in-place turn by ``angle`` radians (positive CCW; 2*pi is a full turn).

        Raises:
            NavigatorError: on a non-finite angle.
        """
        if not math.isfinite(angle):
            raise NavigatorError(f"rotation angle must be finite, got {angle}")
        self._begin(now)
        self._goal = None
        self._mode = "rotate"
        self._rotate_total = float(angle)
        self._rotate_done = 0.0

    def cancel(self) -> None:
        """Stop the running motion (state CANCELED); a no-op when nothing runs."""
        if self._state == NavState.ACTIVE:
            self._finish(NavState.CANCELED, "")

    def status(self) -> NavStatus:
        """The current or last motion's status; ``path`` is the current plan in metres."""
        return NavStatus(state=self._state, reason=self._reason, goal=self._goal, path=list(self._path))

    # -- control loop ---------------------------------------------------------------------
    def update(self, pose: Pose2D, grid: OccupancyGrid, now: float) -> tuple[float, float, float]:
        """Advance the running motion by one control step.

        Args:
            pose: the robot's map-frame pose.
            grid: the robot's own occupancy grid.
            now: robot-clock seconds.

        Returns:
            (vx, vy, wz) body-frame command: m/s forward, m/s left, rad/s CCW. Zero when idle.
        """
        dt = 0.1 if self._last_update is None else max(now - self._last_update, 1e-3)
        self._last_update = now
        self._track_yaw(pose)
        if self._state != NavState.ACTIVE:
            return (0.0, 0.0, 0.0)
        if now - self._started > self.config.timeout:
            return self._fail("timeout")
        if self._check_stuck(pose, now):
            return self._fail("stuck")
        if self._mode == "rotate":
            remaining = self._rotate_total - self._rotate_done
            if abs(remaining) <= self.config.yaw_tolerance:
                return self._succeed()
            return self._turn(remaining, dt)
        if self._mode == "yaw":
            assert self._goal is not None
            err = wrap_angle(self._goal.yaw - pose.yaw)
            if abs(err) <= self.config.yaw_tolerance:
                return self._succeed()
            return self._turn(err, dt)
        return self._update_path(pose, grid, now, dt)

    # -- internals ------------------------------------------------------------------------
    def _update_path(self, pose: Pose2D, grid: OccupancyGrid, now: float, dt: float) -> tuple[float, float, float]:
        goal = self._goal
        assert goal is not None
        if pose.distance_to(goal) <= self._tolerance:
            self._follower.clear()
            if math.isnan(goal.yaw):
                return self._succeed()
            self._mode = "yaw"
            self._reset_progress(pose, now)
            return self._turn(wrap_angle(goal.yaw - pose.yaw), dt)
        blocked = bool(self._path) and self._path_blocked(grid, pose)
        if not self._path or blocked or now - self._last_plan >= self.config.replan_period:
            try:
                path = plan_path(grid, pose, (goal.x, goal.y), self.config.planner)
            except PlannerError:
                path = None  # robot or goal outside the map: same outcome as no path
            self._last_plan = now
            if path is None:
                return self._fail("blocked" if blocked else "no path")
            self._path = path
            # The planner may have snapped an unreachable goal; stop at the path's end then.
            end_gap = math.hypot(path[-1][0] - goal.x, path[-1][1] - goal.y)
            self._follower.set_path(path, tolerance=max(self._tolerance - end_gap, 0.05) if end_gap else None)
        if self._follower.done:
            # Reached the end of a snapped path: as close to the goal as the map allows.
            self._follower.clear()
            if math.isnan(goal.yaw):
                return self._succeed()
            self._mode = "yaw"
            self._reset_progress(pose, now)
            return self._turn(wrap_angle(goal.yaw - pose.yaw), dt)
        cmd = self._follower.command(pose, dt)
        self._wz = cmd[2]
        return cmd

    def _path_blocked(self, grid: OccupancyGrid, pose: Pose2D) -> bool:
        """Whether new lethal/inscribed cells lie on the next stretch of the path."""
        costs_needed = self.config.block_check_distance
        pts: list[tuple[float, float]] = []
        acc = 0.0
        prev = (pose.x, pose.y)
        # Skip the stretch where a plan may leave an inflated zone the robot starts in.
        skip = max(self.config.planner.robot_radius, self.config.planner.start_tolerance)
        for p in self._path:
            step = math.hypot(p[0] - prev[0], p[1] - prev[1])
            acc += step
            prev = p
            if acc < skip:
                continue
            pts.append(p)
            if acc > costs_needed:
                break
        if not pts:
            return False
        res = grid.resolution
        rad = self.config.planner.robot_radius
        cells = np.array([grid.world_to_cell(x, y) for x, y in pts])
        r0 = max(0, int(cells[:, 0].min()) - int(rad / res) - 2)
        c0 = max(0, int(cells[:, 1].min()) - int(rad / res) - 2)
        r1 = min(grid.shape[0], int(cells[:, 0].max()) + int(rad / res) + 3)
        c1 = min(grid.shape[1], int(cells[:, 1].max()) + int(rad / res) + 3)
        if r1 <= r0 or c1 <= c0:
            return False
        sub = OccupancyGrid(
            data=grid.data[r0:r1, c0:c1],
            resolution=res,
            origin=(grid.origin[0] + c0 * res, grid.origin[1] + r0 * res),
        )
        costs = inflate(sub, rad, rad, 0.0)
        local = cells - np.array([r0, c0])
        ok = (local[:, 0] >= 0) & (local[:, 0] < r1 - r0) & (local[:, 1] >= 0) & (local[:, 1] < c1 - c0)
        vals = costs[local[ok, 0], local[ok, 1]]
        return bool(((vals >= INSCRIBED) & (vals != UNKNOWN)).any())

    def _turn(self, err: float, dt: float) -> tuple[float, float, float]:
        c = self.config
        wz_des = float(np.clip(c.yaw_gain * err, -c.max_yaw_rate, c.max_yaw_rate))
        if abs(wz_des) < 0.15 and abs(err) > c.yaw_tolerance:
            wz_des = math.copysign(0.15, err)  # enough to overcome a sluggish base near the end
        dw = float(np.clip(wz_des - self._wz, -c.max_yaw_accel * dt, c.max_yaw_accel * dt))
        self._wz += dw
        return (0.0, 0.0, self._wz)

    def _track_yaw(self, pose: Pose2D) -> None:
        if self._last_yaw is not None:
            d = wrap_angle(pose.yaw - self._last_yaw)
            self._yaw_accum += d
            if self._state == NavState.ACTIVE and self._mode == "rotate":
                self._rotate_done += d
        self._last_yaw = pose.yaw

    def _check_stuck(self, pose: Pose2D, now: float) -> bool:
        c = self.config
        if self._anchor is None or self._yaw_anchor is None:
            self._reset_progress(pose, now)
            return False
        ax, ay, at = self._anchor
        if math.hypot(pose.x - ax, pose.y - ay) >= c.stuck_distance:
            self._anchor = (pose.x, pose.y, now)
        ya, yt = self._yaw_anchor
        if abs(self._yaw_accum - ya) >= c.stuck_angle:
            self._yaw_anchor = (self._yaw_accum, now)
        # Turning in place is progress only while turning is the job.
        last = max(self._anchor[2], self._yaw_anchor[1]) if self._mode != "path" else self._anchor[2]
        return now - last > c.stuck_time

    def _reset_progress(self, pose: Pose2D, now: float) -> None:
        self._anchor = (pose.x, pose.y, now)
        self._yaw_anchor = (self._yaw_accum, now)

    def _begin(self, now: float) -> None:
        self._state = NavState.ACTIVE
        self._reason = ""
        self._started = now
        self._last_plan = -math.inf
        self._path = []
        self._anchor = None
        self._yaw_anchor = None
        self._wz = 0.0
        self._follower.clear()

    def _finish(self, state: NavState, reason: str) -> None:
        self._state = state
        self._reason = reason
        self._follower.clear()
        self._wz = 0.0

    def _fail(self, reason: str) -> tuple[float, float, float]:
        self._finish(NavState.FAILED, reason)
        return (0.0, 0.0, 0.0)

    def _succeed(self) -> tuple[float, float, float]:
        self._finish(NavState.SUCCEEDED, "")
        return (0.0, 0.0, 0.0)
