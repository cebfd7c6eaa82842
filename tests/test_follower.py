"""Pure-pursuit follower: tracks a path, respects limits, body-frame commands."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reasonnav.navigation.follower import FollowerConfig, FollowerError, PathFollower
from reasonnav.types import Pose2D, wrap_angle


def _step(pose: Pose2D, cmd: tuple[float, float, float], dt: float) -> Pose2D:
    vx, vy, wz = cmd
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return Pose2D(pose.x + (c * vx - s * vy) * dt, pose.y + (s * vx + c * vy) * dt, wrap_angle(pose.yaw + wz * dt))


def _l_path() -> list[tuple[float, float]]:
    return [(x, 0.0) for x in np.arange(0.0, 3.0, 0.05)] + [(3.0, y) for y in np.arange(0.0, 2.0, 0.05)] + [(3.0, 2.0)]


def test_follows_l_shaped_path_within_limits() -> None:
    cfg = FollowerConfig()
    f = PathFollower(cfg)
    f.set_path(_l_path())
    pose, dt = Pose2D(0.0, 0.0, math.pi), 0.1  # starts facing backwards: holonomic base still moves
    prev_world = np.zeros(2)
    max_dev = 0.0
    for _ in range(400):
        cmd = f.command(pose, dt)
        speed = math.hypot(cmd[0], cmd[1])
        assert speed <= cfg.max_speed + 1e-9
        assert abs(cmd[2]) <= cfg.max_yaw_rate + 1e-9
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        world = np.array([c * cmd[0] - s * cmd[1], s * cmd[0] + c * cmd[1]])
        assert np.hypot(*(world - prev_world)) <= cfg.max_accel * dt + 1e-9
        prev_world = world
        pose = _step(pose, cmd, dt)
        dev = min(abs(pose.y) if pose.x <= 3.0 else 9.0, abs(pose.x - 3.0) if pose.y >= 0 else 9.0)
        max_dev = max(max_dev, dev)
        if f.done:
            break
    assert f.done
    assert pose.distance_to((3.0, 2.0)) <= cfg.goal_tolerance
    assert max_dev < cfg.lookahead  # corner cut at most by the lookahead
    assert abs(wrap_angle(pose.yaw - math.pi / 2)) < 0.5  # faces the direction of travel


def test_body_frame_command() -> None:
    f = PathFollower(FollowerConfig(max_accel=100.0, face_motion=False))
    f.set_path([(0.0, 0.0), (0.0, 5.0)])
    vx, vy, wz = f.command(Pose2D(0.0, 0.0, 0.0), 0.1)  # path goes North, robot faces East
    assert vy > 0.1 and abs(vx) < 1e-6 and wz == 0.0


def test_done_stops_and_bad_path() -> None:
    f = PathFollower()
    assert f.done and f.command(Pose2D(0, 0), 0.1) == (0.0, 0.0, 0.0)
    f.set_path([(0.0, 0.0)])
    f.command(Pose2D(0.0, 0.0), 0.1)
    assert f.done
    with pytest.raises(FollowerError, match="non-empty"):
        f.set_path([])
