"""SLAM in the low-level stream (navigation/slam.py): a loop around a block of rooms closes, a landmark
read before the closure stays at its door, a floor change starts a fresh map, odometry presets."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from reasonnav.navigation.slam import SlamConfig
from reasonnav.perception.landmarks import DOOR, Landmark, MemoryBank
from reasonnav.sim.floorplan import load_floorplan
from reasonnav.sim.robot import ODOMETRY_PRESETS, SimConfig, SimRobot, SimRobotError
from reasonnav.types import wrap_angle

# A 20 m x 14 m ring of 2.4 m corridors around a block of two rooms: one lap is about 60 m.
RING = """
name: ring
description: A ring corridor around a block of two rooms (SLAM loop tests).
wall_height: 3.0
wall_thickness: 0.2
floor_height: 4.0
floors:
  - level: 1
    corridors:
      - {id: S, rect: [0.0, 0.0, 20.0, 2.4]}
      - {id: N, rect: [0.0, 11.6, 20.0, 14.0]}
      - {id: W, rect: [0.0, 2.4, 2.4, 11.6]}
      - {id: E, rect: [17.6, 2.4, 20.0, 11.6]}
    rooms:
      - {number: "101", rect: [2.6, 2.6, 9.9, 11.4], door: {wall: south, offset: 2.0, width: 1.0}}
      - {number: "102", rect: [10.1, 2.6, 17.4, 11.4], door: {wall: north, offset: 3.0, width: 1.0}}
start: {floor: 1, x: 1.2, y: 1.2, yaw: 0.0}
"""

LAP = [(18.8, 1.2), (18.8, 12.8), (1.2, 12.8), (1.2, 1.2), (8.0, 1.2)]


def ring_plan(tmp_path: Path):
    path = tmp_path / "ring.yaml"
    path.write_text(RING)
    return load_floorplan(path)


def drive_to(robot: SimRobot, goal: tuple[float, float], speed: float = 0.6, on_scan=None) -> None:
    """Scripted drive on the true pose (what is under test is the estimate, not the navigation)."""
    last = None
    for _ in range(20000):
        t = robot.truth_pose()
        dx, dy = goal[0] - t.x, goal[1] - t.y
        d = math.hypot(dx, dy)
        if d < 0.15:
            break
        err = wrap_angle(math.atan2(dy, dx) - t.yaw)
        v = speed * min(1.0, d / 0.6)
        c, s = math.cos(t.yaw), math.sin(t.yaw)
        ux, uy = dx / d * v, dy / d * v
        robot.drive(c * ux + s * uy, -s * ux + c * uy, float(np.clip(2.0 * err, -1.0, 1.0)))
        robot.spin_once(robot.config.step)
        scan = robot.scan()
        if on_scan is not None and scan is not None and scan.stamp != last:
            last = scan.stamp
            on_scan()
    robot.cancel()


def error(a, b) -> float:
    return math.hypot(a.x - b.x, a.y - b.y)


# Odometry with a strong heading drift, so that the loop has something to close.
DRIFTY = {"odom_trans_noise": 0.02, "odom_rot_noise": 0.02, "odom_drift_noise": 0.012}


def test_loop_around_a_block_closes_and_beats_raw_odometry(tmp_path: Path) -> None:
    plan = ring_plan(tmp_path)
    robot = SimRobot(plan, SimConfig(camera_rate=0.0, slam=True, **DRIFTY), seed=3)
    try:
        for wp in LAP:
            drive_to(robot, wp)
        truth = robot.truth_pose()
        e_slam, e_odom = error(robot.pose(), truth), error(robot.odometry_pose(), truth)
        stats = robot.slam.stats
        print(f"after {robot.distance_travelled:.1f} m: SLAM error {e_slam:.3f} m, odometry {e_odom:.3f} m, "
              f"{stats.loop_closures} loop closures, {stats.map_rebuilds} map rebuilds")
        assert robot.distance_travelled > 55
        assert stats.loop_closures >= 1, "driving back past the start should close the loop"
        # Stated factor: after the lap SLAM is at least 5 times closer to the truth than raw odometry.
        assert e_odom > 0.1, f"the drive should drift ({e_odom:.3f} m)"
        assert e_slam * 5 < e_odom and e_slam < 0.05
    finally:
        robot.close()


def test_landmark_read_before_the_closure_stays_at_its_door(tmp_path: Path) -> None:
    # Dead-reckoning front end (the scans switched off in it): drift piles up along the lap
    # and only the loop closure corrects it, so the anchored landmark must move to stay right.
    plan = ring_plan(tmp_path)
    slam_cfg = SlamConfig(icp_info_scale=0.0)
    drifty = {**DRIFTY, "odom_drift_noise": 0.04}
    robot = SimRobot(plan, SimConfig(camera_rate=0.0, slam=True, **drifty), seed=3)
    robot.slam.config = slam_cfg
    bank = MemoryBank()
    bank.anchor_source = robot.slam
    door = (12.6 + 0.5, 11.5)  # room 102's door centre (north wall, offset 3.0, width 1.0)
    try:
        for wp in LAP[:2]:
            drive_to(robot, wp)
        drive_to(robot, (13.1, 12.8))
        # "Read" the door as the camera would: its true offset from the robot, placed with the estimate.
        t, e = robot.truth_pose(), robot.pose()
        rel = ((door[0] - t.x) * math.cos(t.yaw) + (door[1] - t.y) * math.sin(t.yaw),
               -(door[0] - t.x) * math.sin(t.yaw) + (door[1] - t.y) * math.cos(t.yaw))
        seen = (e.x + rel[0] * math.cos(e.yaw) - rel[1] * math.sin(e.yaw),
                e.y + rel[0] * math.sin(e.yaw) + rel[1] * math.cos(e.yaw))
        bank.upsert(Landmark(id="door_0", category=DOOR, position=(seen[0], seen[1], 1.0), floor=1))
        before = math.dist(seen, door)
        loops_before = robot.slam.stats.loop_closures
        for wp in LAP[2:]:
            drive_to(robot, wp)
        assert robot.slam.stats.loop_closures > loops_before
        bank.reanchor()
        after = math.dist(bank.get("door_0").xy, door)
        print(f"door read {before:.3f} m off; after the loop closure {after:.3f} m off")
        assert before > 0.3, "the drift should have misplaced the door when it was read"
        assert after <= 0.3
    finally:
        robot.close()


def test_floor_change_starts_a_fresh_map_and_graph(tmp_path: Path) -> None:
    robot = SimRobot(ring_plan(tmp_path), SimConfig(camera_rate=0.0, slam=True), seed=0)
    try:
        drive_to(robot, (6.0, 1.2))
        assert robot.slam.stats.keyframes >= 5
        explored = robot.mapper.explored_area()
        assert explored > 10.0
        pose = robot.pose()
        robot.reset_map()  # what ResetMaps calls on a floor change
        assert len(robot.slam.keyframes) == 0 and robot.slam.stats.resets == 1
        assert robot.mapper.explored_area() == 0.0
        assert error(robot.pose(), pose) < 1e-9, "the pose estimate carries on"
        robot.spin_once(0.5)
        assert len(robot.slam.keyframes) == 1 and 0 < robot.mapper.explored_area() < explored
    finally:
        robot.close()


def test_odometry_presets() -> None:
    harsh = SimConfig(odometry_noise="harsh")
    assert harsh.odom_drift_noise == pytest.approx(4 * SimConfig().odom_drift_noise)
    assert harsh.odom_slip_rate > 0 and harsh.odom_slip_frac > 0
    default = SimConfig(odometry_noise="default")
    assert {k: getattr(default, k) for k in ODOMETRY_PRESETS["default"]} == {
        k: getattr(SimConfig(), k) for k in ODOMETRY_PRESETS["default"]}
    with pytest.raises(SimRobotError, match="unknown preset 'wobbly'"):
        SimConfig(odometry_noise="wobbly").validate()


def test_harsh_odometry_drifts_more_than_default(tmp_path: Path) -> None:
    plan = ring_plan(tmp_path)
    errs = {}
    for name in ("default", "harsh"):
        robot = SimRobot(plan, SimConfig(camera_rate=0.0, odometry_noise=name), seed=1)
        try:
            drive_to(robot, (18.8, 1.2))
            drive_to(robot, (18.8, 12.8))
            errs[name] = error(robot.pose(), robot.truth_pose())
            assert robot.pose() == robot.odometry_pose()  # SLAM off: the estimate is raw odometry
        finally:
            robot.close()
    assert errs["harsh"] > 2 * errs["default"], errs


def test_icp_recovers_a_known_offset() -> None:
    from reasonnav.navigation.slam import LocalMap, point_normals, transform_points

    # An L-shaped room corner plus a pillar: enough geometry to fix x, y and yaw.
    wall_a = np.column_stack([np.linspace(-3, 3, 121), np.full(121, 2.0)])
    wall_b = np.column_stack([np.full(81, 3.0), np.linspace(-2, 2, 81)])
    ang = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    pillar = np.column_stack([-1 + 0.3 * np.cos(ang), -1 + 0.3 * np.sin(ang)])
    world = np.concatenate([wall_a, wall_b, pillar])
    normals, flat = point_normals(world)
    target = LocalMap(world[flat], normals[flat])
    truth = np.array([0.12, -0.08, 0.04])
    c, s = math.cos(truth[2]), math.sin(truth[2])
    local = (world - truth[:2]) @ np.array([[c, -s], [s, c]])  # world points in the robot frame
    assert np.allclose(transform_points(truth, local), world)
    m = target.match(local, np.zeros(3), max_dist=0.3, iterations=15, sigma=0.02)
    assert np.allclose(m.pose, truth, atol=5e-3), m.pose
    assert m.inliers > 0.9 and m.rmse < 0.01


def test_bench_slam_refuses_bad_input_and_reports_both_estimates(tmp_path: Path, capsys) -> None:
    from reasonnav.navigation.slam_bench import main

    assert main(["--noise", "wobbly"]) == 2
    assert "unknown noise preset" in capsys.readouterr().err
    assert main(["--distance", "0"]) == 2
    (tmp_path / "ring.yaml").write_text(RING)
    out = tmp_path / "rows.json"
    assert main(["--worlds", str(tmp_path / "ring.yaml"), "--noise", "harsh", "--distance", "25",
                 "--json", str(out)]) == 0
    import json

    row = json.loads(out.read_text())[0]
    assert row["distance_m"] >= 25 and row["noise"] == "harsh"
    for key in ("slam_ate_rmse_m", "slam_ate_max_m", "odom_ate_rmse_m", "odom_ate_max_m", "slam_map_iou",
                "odom_map_iou", "slam_cpu_per_scan_ms"):
        assert row[key] >= 0, key
    assert row["slam_map_iou"] > 0.8


def test_front_end_weighs_good_odometry_above_a_weaker_scan_match() -> None:
    from reasonnav.navigation.slam import LocalMap, _rot3, point_normals

    # A corridor: two long walls (they fix y and yaw, not x) and one door jamb that does fix x,
    # drawn 3 cm off in the map (a map error). With the odometry's covariance as the prior, the
    # match keeps the odometry's x (good odometry is not overridden by a weakly constrained match)
    # and still corrects y from the walls over a few scans; with a weak 5 cm prior the jamb drags x
    # by centimetres (the front end before the odometry was weighed by its covariance).
    xs = np.linspace(-6, 6, 241)
    walls = np.concatenate([np.column_stack([xs, np.full_like(xs, y)]) for y in (1.2, -1.2)])
    jamb = np.column_stack([np.full(15, 2.0), np.linspace(1.2, 0.5, 15)])
    scan = np.concatenate([walls, jamb])  # what the robot sees, in its frame, at the true pose 0
    normals, flat = point_normals(np.concatenate([walls, jamb + [0.03, 0.0]]))
    target = LocalMap(np.concatenate([walls, jamb + [0.03, 0.0]])[flat], normals[flat])
    pred = np.array([0.0, 0.02, 0.0])  # odometry's prediction: right along x, 2 cm off across
    cfg = SlamConfig()
    prior = np.linalg.inv(_rot3(0.0) @ cfg.odometry_cov(np.array([0.06, 0.0, 0.0])) @ _rot3(0.0).T)
    weak = target.match(scan, pred, 0.3, 10, cfg.sigma_point, prior=np.diag([1 / 0.05**2, 1 / 0.05**2, 1 / 0.02**2]))
    pose = pred
    for _ in range(10):  # ten scans standing in the same place (the prior of a 6 cm step each time)
        pose = target.match(scan, pose, 0.3, 10, cfg.sigma_point, prior=prior).pose
    print(f"odometry-weighted after 10 scans: {pose}, weak prior: {weak.pose}")
    assert abs(pose[0]) < 0.01 and abs(pose[1]) < 0.003
    assert weak.pose[0] > 0.02


def test_a_loop_match_the_pose_graph_cannot_explain_is_gated(tmp_path: Path) -> None:
    # After a lap with default odometry the graph knows both ends of the loop to about a centimetre:
    # the true closure passes the chi-square gate; the same match slid 0.35 m along the corridor (the
    # false closure once seen on the hospital at 356 m) does not.
    plan = ring_plan(tmp_path)
    robot = SimRobot(plan, SimConfig(camera_rate=0.0, slam=True), seed=4)
    try:
        for wp in LAP:
            drive_to(robot, wp)
        slam = robot.slam
        assert slam.stats.loop_closures >= 1
        kf = slam.keyframes[-1]
        j = slam.nearest_keyframe((float(kf.pose[0]), float(kf.pose[1])))
        if kf.id - j < slam.config.loop_min_separation:
            j = 0
        cov = np.diag([0.01**2, 0.01**2, 0.003**2])
        assert slam._consistent(j, kf, kf.pose.copy(), cov)
        slid = kf.pose + np.array([0.35, 0.0, 0.0])
        assert not slam._consistent(j, kf, slid, cov)
    finally:
        robot.close()


def test_scans_taken_standing_still_keep_the_estimate_without_matching(tmp_path: Path) -> None:
    robot = SimRobot(ring_plan(tmp_path), SimConfig(slam=True, **DRIFTY), seed=4)
    try:
        drive_to(robot, (8.0, 1.2))
        slam = robot.slam
        robot.drive(0.0, 0.0, 0.0)
        for _ in range(int(0.5 / robot.config.step)):  # come to a stop
            robot.spin_once(robot.config.step)
        moved_scans, still0 = slam.stats.scans, slam.stats.still_scans
        before = slam.pose
        for _ in range(int(3.0 / robot.config.step)):  # 3 s standing: about 30 scans
            robot.spin_once(robot.config.step)
        still = slam.stats.still_scans - still0
        assert still >= 0.8 * (slam.stats.scans - moved_scans) and still >= 20
        assert slam.pose == before  # nothing matched, nothing moved
        drive_to(robot, (12.0, 1.2))  # moving again: scans are matched again
        assert slam.stats.still_scans - still0 == still
        assert error(robot.pose(), robot.truth_pose()) < 0.15
    finally:
        robot.close()
