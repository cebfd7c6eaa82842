"""Navigator in a synthetic grid world with a kinematic integrator."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reasonnav.navigation.navigator import NavConfig, Navigator, NavigatorError
from reasonnav.types import NavState, OccupancyGrid, Pose2D, wrap_angle

RES = 0.05
DT = 0.1


def _world() -> OccupancyGrid:
    """10 m x 6 m, two rooms joined by a 1.2 m doorway at x = 5 m."""
    data = np.zeros((120, 200), dtype=np.int8)
    data[:3, :] = data[-3:, :] = 100
    data[:, :3] = data[:, -3:] = 100
    data[:, 99:101] = 100
    data[48:72, 99:101] = 0
    return OccupancyGrid(data=data, resolution=RES, origin=(0.0, 0.0))


def _step(pose: Pose2D, cmd: tuple[float, float, float], dt: float = DT) -> Pose2D:
    vx, vy, wz = cmd
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return Pose2D(pose.x + (c * vx - s * vy) * dt, pose.y + (s * vx + c * vy) * dt, wrap_angle(pose.yaw + wz * dt))


def _run(nav: Navigator, pose: Pose2D, grid: OccupancyGrid, t: float, seconds: float, move: bool = True):
    trace = [pose]
    while t < seconds:
        cmd = nav.update(pose, grid, t)
        if move:
            pose = _step(pose, cmd)
            r, c = grid.world_to_cell(pose.x, pose.y)
            assert grid.data[r, c] < 65, f"drove into an obstacle at {pose}"
        trace.append(pose)
        t += DT
        if nav.status().done:
            break
    return pose, t, trace


def test_reaches_goal_through_doorway_and_turns_to_goal_yaw() -> None:
    grid = _world()
    nav = Navigator()
    pose = Pose2D(1.5, 1.5, 0.0)
    nav.set_goal(Pose2D(8.5, 4.5, math.pi / 2), tolerance=0.2, now=0.0)
    assert nav.status().state == NavState.ACTIVE
    pose, t, trace = _run(nav, pose, grid, 0.0, 120.0)
    st = nav.status()
    assert st.state == NavState.SUCCEEDED, st
    assert pose.distance_to((8.5, 4.5)) <= 0.2 + 1e-6
    assert abs(wrap_angle(pose.yaw - math.pi / 2)) <= nav.config.yaw_tolerance + 1e-6
    assert any(abs(p.x - 5.0) < 0.1 and 2.4 < p.y < 3.6 for p in trace)  # went through the doorway
    assert st.path and st.goal == Pose2D(8.5, 4.5, math.pi / 2)


def test_reports_no_path() -> None:
    grid = _world()
    grid.data[:, 99:101] = 100  # close the doorway
    cfg = NavConfig()
    cfg.planner.allow_unknown = False
    nav = Navigator(cfg)
    nav.set_goal(Pose2D(8.5, 3.0), tolerance=0.2, now=0.0)
    nav.update(Pose2D(1.5, 1.5), grid, 0.1)
    st = nav.status()
    assert st.state == NavState.FAILED and st.reason == "no path"


def test_reports_stuck_when_commands_do_not_move_the_robot() -> None:
    grid = _world()
    nav = Navigator(NavConfig(stuck_time=5.0))
    nav.set_goal(Pose2D(4.0, 3.0), tolerance=0.2, now=0.0)
    _, t, _ = _run(nav, Pose2D(1.5, 1.5), grid, 0.0, 30.0, move=False)
    st = nav.status()
    assert st.state == NavState.FAILED and st.reason == "stuck"
    assert 5.0 <= t <= 6.0


def test_timeout() -> None:
    grid = _world()
    nav = Navigator(NavConfig(timeout=3.0))
    nav.set_goal(Pose2D(8.5, 4.5), tolerance=0.2, now=0.0)
    _run(nav, Pose2D(1.5, 1.5), grid, 0.0, 30.0)
    assert nav.status().reason == "timeout"


def test_replans_around_new_obstacle() -> None:
    grid = _world()
    nav = Navigator()
    pose = Pose2D(1.0, 3.0, 0.0)
    nav.set_goal(Pose2D(4.0, 3.0, math.nan), tolerance=0.2, now=0.0)
    pose, t, _ = _run(nav, pose, grid, 0.0, 0.5)
    assert nav.status().state == NavState.ACTIVE
    first = nav.status().path
    assert all(abs(y - 3.0) < 0.2 for _, y in first)  # straight line east
    grid.data[40:80, 48:52] = 100  # a box appears across the straight line at x = 2.5 m
    pose, t, trace = _run(nav, pose, grid, t, 60.0)
    assert nav.status().state == NavState.SUCCEEDED
    assert any(abs(p.y - 3.0) > 1.0 for p in trace)  # went round it


def test_rotate_full_turn_and_cancel() -> None:
    grid = _world()
    nav = Navigator()
    pose = Pose2D(2.0, 3.0, 0.5)
    nav.rotate(2 * math.pi, now=0.0)
    pose, t, trace = _run(nav, pose, grid, 0.0, 30.0)
    assert nav.status().state == NavState.SUCCEEDED
    turned = sum(wrap_angle(b.yaw - a.yaw) for a, b in zip(trace[:-1], trace[1:], strict=True))
    assert turned == pytest.approx(2 * math.pi, abs=0.15)
    assert pose.distance_to((2.0, 3.0)) < 1e-9

    nav.set_goal(Pose2D(8.0, 3.0), tolerance=0.2, now=t)
    pose, t, _ = _run(nav, pose, grid, t, t + 1.0)
    nav.cancel()
    assert nav.status().state == NavState.CANCELED
    assert nav.update(pose, grid, t + 0.1) == (0.0, 0.0, 0.0)


def test_bad_requests() -> None:
    nav = Navigator()
    with pytest.raises(NavigatorError, match="tolerance"):
        nav.set_goal(Pose2D(1.0, 1.0), tolerance=0.0, now=0.0)
    with pytest.raises(NavigatorError, match="finite"):
        nav.rotate(math.inf, now=0.0)
    assert nav.status().state == NavState.IDLE
