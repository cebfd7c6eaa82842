import math

import numpy as np
import pytest

from reasonnav.robot import Robot
from reasonnav.sim.floorplan import Corridor, Door, Elevator, Floor, FloorPlan, Npc, Room, Start
from reasonnav.sim.robot import SimConfig, SimRobot, SimRobotError, spoken_floor
from reasonnav.types import NavState, Pose2D


def _plan() -> FloorPlan:
    f1 = Floor(
        level=1,
        corridors=[Corridor(id="C", rect=(0.0, 0.0, 12.0, 2.4))],
        rooms=[Room(number="101", rect=(1.0, 2.6, 5.0, 6.6), door=Door(wall="south", offset=2.0)),
               Room(number="102", rect=(1.0, -4.2, 5.0, -0.2), door=Door(wall="north", offset=2.0))],
        npcs=[Npc(id="N1", name="Nurse Kim", role="nurse", pos=(9.0, 1.2), yaw=180.0, knows=["101", "102"])],
    )
    f2 = Floor(level=2, corridors=[Corridor(id="C2", rect=(0.0, 0.0, 12.0, 2.4))],
               rooms=[Room(number="201", rect=(1.0, 2.6, 5.0, 6.6), door=Door(wall="south", offset=2.0))])
    lift = Elevator(id="E1", rect=(10.5, -2.4, 12.0, -0.2), door=Door(wall="north", offset=0.75, width=1.0),
                    floors=[1, 2], travel_time=3.0)
    return FloorPlan(name="t", floors=[f1, f2], elevators=[lift], start=Start(floor=1, x=1.0, y=1.2))


def _robot(**kw) -> SimRobot:
    cfg = SimConfig(camera_rate=kw.pop("camera_rate", 0.0), lidar_noise=kw.pop("lidar_noise", 0.0))
    return SimRobot(_plan(), cfg, **kw)


def test_is_a_robot():
    r = _robot()
    assert isinstance(r, Robot)
    r.close()


def test_cannot_drive_through_walls():
    r = _robot()
    r.drive(0.0, 0.7, 0.0)  # north, into the wall at y = 2.4 (room 101's door is at x 2.5..3.5)
    r.spin_once(5.0)
    t = r.truth_pose()
    assert r.blocked
    assert 2.4 - 0.3 - 0.06 < t.y <= 2.4 - 0.3 + 1e-6
    assert r.world.is_free(t.x, t.y, 1, clearance=0.29)
    r.close()


def test_doorway_is_traversable():
    r = _robot(start=Start(floor=1, x=3.0, y=1.2, yaw=90.0))
    r.drive(0.6, 0.0, 0.0)  # forward = north, through the door of room 101
    r.spin_once(6.0)
    t = r.truth_pose()
    assert t.y > 3.5 and not r.blocked
    assert 1.0 < t.x < 5.0
    assert r.distance_travelled == pytest.approx(t.y - 1.2, abs=0.02)
    r.close()


def test_lidar_ranges_match_known_walls():
    r = _robot()
    s = r.scan()
    assert s is not None and len(s.ranges) == 360
    i = lambda a: int(round((a - s.angle_min) / s.angle_increment)) % 360  # noqa: E731
    assert s.ranges[i(math.pi / 2)] == pytest.approx(1.2, abs=0.02)  # north wall y = 2.4
    assert s.ranges[i(-math.pi / 2)] == pytest.approx(1.2, abs=0.02)  # south wall y = 0
    assert s.ranges[i(math.pi)] == pytest.approx(1.0, abs=0.02)  # west wall x = 0
    assert s.ranges[i(0.0)] == pytest.approx(9.0 - 1.0 - 0.22, abs=0.02)  # the nurse's body
    r.close()
    noisy = _robot(lidar_noise=0.005)
    assert np.median(np.abs(noisy.scan().ranges[[i(math.pi / 2), i(-math.pi / 2)]] - 1.2)) < 0.02
    noisy.close()


def test_segmentation_ids_map_to_registry_labels():
    r = SimRobot(_plan(), SimConfig(), start=Start(floor=1, x=0.6, y=1.2, yaw=0.0))
    f = r.camera_frame()
    assert f is not None and f.rgb.shape == (120, 160, 3) and f.segmentation.shape == (120, 160)  # the default stream
    ids = {int(b) for b in np.unique(f.segmentation) if b >= 0}
    labels = {r.world.labels[b] for b in ids if b in r.world.labels}
    assert {"door", "room label", "person"} <= labels
    person = next(b for b in ids if r.world.labels.get(b) == "person")
    assert r.world.elements[person] == "N1"
    # Depth at the person's pixels is the distance to the nurse along the optical axis.
    d = f.depth[f.segmentation == person]
    assert np.median(d) == pytest.approx(9.0 - 0.6 - 0.1 - 0.22, abs=0.15)
    # Unprojecting the person's centre pixel lands near the nurse in the map frame.
    vs, us = np.nonzero(f.segmentation == person)
    pt = f.unproject(float(np.median(us)), float(np.median(vs)))
    assert math.hypot(pt[0] - 9.0, pt[1] - 1.2) < 0.35
    full = r.camera_frame(full_resolution=True)
    assert full.rgb.shape == (720, 960, 3) and full.intrinsics[0] == pytest.approx(6 * f.intrinsics[0])
    r.close()


def test_pan_tilt_rate_and_limits_and_clock():
    r = _robot()
    assert r.clock() == 0.0
    r.set_pan_tilt(1.0, 0.3)
    r.camera_frame(full_resolution=True)
    r.pose()
    assert r.clock() == 0.0 and r.pan_tilt() == (0.0, 0.0)  # nothing moves outside spin_once
    r.spin_once(0.1)
    pan, tilt = r.pan_tilt()
    assert pan == pytest.approx(0.2) and tilt == pytest.approx(0.2) and not r.pan_tilt_reached()
    r.spin_once(0.5)
    assert r.pan_tilt_reached() and r.pan_tilt() == pytest.approx((1.0, 0.3))
    r.set_pan_tilt(3.1, -2.0)  # beyond +-170 deg pan and +-45 deg tilt
    r.spin_once(5.0)
    assert r.pan_tilt() == pytest.approx((math.radians(170), -math.radians(45)))
    r.spin_once(0.12)
    r.spin_once(0.03)
    assert r.clock() == pytest.approx(5.75)
    with pytest.raises(SimRobotError):
        r.spin_once(-1.0)
    with pytest.raises(SimRobotError):
        r.press("up please")
    r.close()


def test_talking_to_a_person():
    r = _robot(start=Start(floor=1, x=7.8, y=1.2, yaw=0.0))
    r.say("Excuse me, where is room 101?")
    assert r.speaking()
    r.listen(20.0)
    assert r.heard() is None
    for _ in range(300):
        r.spin_once(0.1)
        if r.heard() is not None:
            break
    answer = r.heard()
    assert answer and r.clock() > 2.0
    assert [d["speaker"] for d in r.dialogue] == ["robot", "N1"]
    # Nobody in front: silence after the timeout.
    r2 = _robot()
    r2.say("Hello?")
    r2.listen(3.0)
    r2.spin_once(4.0)
    assert r2.heard() == ""
    r.close()
    r2.close()


def test_elevator_ride():
    assert spoken_floor("Could you press floor 2 please") == 2
    assert spoken_floor("the 3rd floor") == 3 and spoken_floor("hello") is None
    r = _robot(start=Start(floor=1, x=11.25, y=0.9, yaw=-90.0))
    assert r.press("call")
    for _ in range(100):
        r.spin_once(0.1)
        if r.elevators.car("E1").door_open_fraction > 0.99:
            break
    assert r.elevators.car("E1").door_open_fraction > 0.99
    r.drive(0.5, 0.0, 0.0)  # south into the car
    r.spin_once(3.0)
    r.cancel()
    r.drive(0.0, 0.0, 0.0)
    r.spin_once(0.5)
    assert r.truth_pose().y < -0.6
    r.say("Please press floor 2")
    for _ in range(400):
        r.spin_once(0.1)
        if r.floor() == 2:
            break
    assert r.floor() == 2
    assert r.world.active_level == 2
    assert "floor 2" in " ".join(d["text"] for d in r.dialogue)
    r.close()


def test_navigate_to_on_own_map():
    r = _robot()
    if r.navigator is None:
        pytest.skip("navigator not available")
    r.navigate_to(Pose2D(6.0, 1.2, 0.0), tolerance=0.3)
    for _ in range(600):
        r.spin_once(0.1)
        if r.navigation_status().done:
            break
    assert r.navigation_status().state == NavState.SUCCEEDED
    assert r.truth_pose().distance_to((6.0, 1.2)) < 0.5
    r.close()


def test_brushing_a_door_jamb_slides_past_instead_of_wedging():
    # Leaving room 101 diagonally (South-West) through its door (x 2.5-3.5): the base meets the
    # western jamb, slides along it and comes out into the corridor, never inside a wall.
    r = _robot(start=Start(floor=1, x=2.85, y=2.75, yaw=-135.0))
    r.drive(0.4, 0.0, 0.0)
    for _ in range(60):
        r.spin_once(0.1)
        t = r.truth_pose()
        assert r.world.is_free(t.x, t.y, 1, clearance=0.29)
    t = r.truth_pose()
    assert t.y < 2.0, f"wedged in the doorway at {t}"
    r.close()


def test_still_scene_reuses_the_exact_frame_and_motion_renders_anew():
    cfg = SimConfig(camera_rate=5.0, lidar_noise=0.0)
    r = SimRobot(_plan(), cfg)
    fresh = SimRobot(_plan(), SimConfig(camera_rate=5.0, lidar_noise=0.0, reuse_frames=False))
    try:
        r.spin_once(1.0)  # standing still, head still: nothing in view moves
        fresh.spin_once(1.0)
        assert r.render_stats["reused"] >= 4 and fresh.render_stats["reused"] == 0
        a, b = r.camera_frame(), fresh.camera_frame()
        assert np.array_equal(a.rgb, b.rgb) and np.array_equal(a.depth, b.depth)
        assert np.array_equal(a.segmentation, b.segmentation)
        assert not a.rgb.flags.writeable  # shared between re-uses
        rendered = r.render_stats["rendered"]
        r.set_pan_tilt(0.5, 0.0)  # the head turns: new pixels
        r.spin_once(0.4)
        assert r.render_stats["rendered"] > rendered
        rendered = r.render_stats["rendered"]
        r.spin_once(1.0)  # head arrived and still again
        version = r.world.scene_version
        r.world.place_npc("N1", 8.0, 1.0, 0.0)  # someone moves: the scene changed
        assert r.world.scene_version > version
        before = r.render_stats["rendered"]
        r.spin_once(0.2)
        assert r.render_stats["rendered"] > before >= rendered
    finally:
        r.close()
        fresh.close()


def test_still_robot_reuses_the_lidar_cast_with_fresh_noise_and_motion_casts_anew():
    # Same seed, with and without re-use: the scans must be bit-identical (noise drawn alike).
    r = SimRobot(_plan(), SimConfig(camera_rate=0.0, lidar_noise=0.02), seed=3)
    fresh = SimRobot(_plan(), SimConfig(camera_rate=0.0, lidar_noise=0.02, reuse_frames=False), seed=3)
    try:
        r.spin_once(1.0)
        fresh.spin_once(1.0)
        assert r.render_stats["scans_reused"] >= 8 and fresh.render_stats["scans_reused"] == 0
        a, b = r.scan(), fresh.scan()
        assert np.array_equal(a.ranges, b.ranges)
        r.spin_once(0.1)
        assert not np.array_equal(r.scan().ranges, a.ranges)  # a re-used cast still gets fresh noise
        cast = r.render_stats["scans_cast"]
        r.world.place_npc("N1", 7.0, 1.0, 0.0)  # someone moves: cast again
        r.spin_once(0.1)
        assert r.render_stats["scans_cast"] > cast
        cast = r.render_stats["scans_cast"]
        r.drive(0.3, 0.0, 0.0)
        r.spin_once(0.5)
        assert r.render_stats["scans_cast"] >= cast + 4
    finally:
        r.close()
        fresh.close()


def test_reading_the_map_never_changes_what_is_published():
    # The map is published on the robot's own schedule (map_rate), whoever reads it: a recorder or
    # a live view reading it at other moments than the agent must not change the agent's episode.
    # Robot A is read after every step, robot B only every 0.7 s; both drive to the same goal.
    a, b = _robot(), _robot()
    if a.navigator is None:
        pytest.skip("navigator not available")
    seen_a: dict[float, bytes] = {}
    seen_b: dict[float, bytes] = {}
    for r in (a, b):
        r.navigate_to(Pose2D(8.0, 1.2, 0.0), tolerance=0.3)
    for k in range(300):
        a.spin_once(0.1)
        b.spin_once(0.1)
        g = a.occupancy()
        seen_a[round(g.stamp, 6)] = g.data.tobytes()
        if k % 7 == 6:
            h = b.occupancy()
            seen_b[round(h.stamp, 6)] = h.data.tobytes()
    assert len(seen_a) >= 40 and len(seen_b) >= 30
    assert set(seen_b) <= set(seen_a), sorted(set(seen_b) - set(seen_a))[:5]
    assert all(seen_b[t] == seen_a[t] for t in seen_b)
    assert a.truth_pose() == b.truth_pose()
    assert a.navigation_status().state == b.navigation_status().state == NavState.SUCCEEDED
    a.close()
    b.close()
