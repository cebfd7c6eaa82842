import math

import numpy as np

from reasonnav.behaviors.geometry import (
    approach_pose,
    crop_around,
    first_clear,
    free_spot_near,
    is_clear,
    pan_tilt_towards,
    project,
    sees,
    stand_off_pose,
)
from reasonnav.perception.landmarks import Landmark
from reasonnav.types import CameraFrame, OccupancyGrid, Pose2D


def test_stand_off_and_approach_poses():
    door = Landmark(id="door_0", category="door", position=(3.0, 2.4, 1.4), normal=-math.pi / 2)
    p = stand_off_pose(door, Pose2D(0, 0, 0), 1.5)
    assert math.isclose(p.x, 3.0, abs_tol=1e-9) and math.isclose(p.y, 0.9) and math.isclose(p.yaw, math.pi / 2)
    person = Landmark(id="person_0", category="person", position=(4.0, 0.0, 0.9))
    q = stand_off_pose(person, Pose2D(0, 0, 0), 1.0)
    assert math.isclose(q.x, 3.0) and math.isclose(q.yaw, 0.0, abs_tol=1e-9)
    front = Landmark(id="frontier_1_1", category="frontier", position=(1.0, 1.0, 0.0))
    f = approach_pose(front, Pose2D(0, 0, 0), 1.0)
    assert (f.x, f.y) == (1.0, 1.0) and math.isclose(f.yaw, math.pi / 4)


def test_pan_tilt_towards_and_projection():
    pan, tilt = pan_tilt_towards(Pose2D(0, 0, math.pi / 2), (1.0, 1.0, 1.45 + math.sqrt(2)), 1.45)
    assert math.isclose(pan, -math.pi / 4) and math.isclose(tilt, math.pi / 4)
    # Camera at the origin looking along +x (map): optical z = map x, optical x = -map y, optical y = -map z.
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2] = [0, -1, 0], [0, 0, -1], [1, 0, 0]
    frame = CameraFrame(rgb=np.zeros((100, 200, 3), np.uint8), depth=np.ones((100, 200), np.float32),
                        intrinsics=(100.0, 100.0, 99.5, 49.5), world_T_cam=T, stamp=0.0)
    u, v, z = project(frame, (2.0, 0.0, 0.0))
    assert math.isclose(u, 99.5) and math.isclose(v, 49.5) and math.isclose(z, 2.0)
    assert project(frame, (-1.0, 0.0, 0.0)) is None
    crop = crop_around(frame, (2.0, 0.0, 0.0), (0.3, 0.15))
    assert crop is not None and crop.shape[0] >= 16 and crop.shape[1] >= 16


def test_is_clear_on_the_robots_map():
    data = np.zeros((40, 40), np.int8)
    data[20, 20] = 100  # one occupied cell at (1.025, 1.025)
    grid = OccupancyGrid(data=data, resolution=0.05, origin=(0.0, 0.0))
    assert not is_clear(grid, 1.0, 1.0, 0.3)
    assert is_clear(grid, 1.5, 1.0, 0.3)
    poses = [Pose2D(1.0, 1.0), Pose2D(1.6, 1.0)]
    assert first_clear(grid, poses, 0) == poses[1]
    assert first_clear(None, poses, 0) == poses[0]


def test_a_frontier_against_an_unmapped_wall_is_pulled_into_seen_free_space():
    # A corridor seen free for y in [0, 2.4); everything south of it still unknown (the wall there
    # has not been mapped). A frontier on the corridor's south edge becomes a goal inside the corridor.
    data = np.full((100, 100), -1, np.int8)  # 5 m x 5 m, origin (0, -2.5)
    data[50:98, :] = 0  # y from 0.0 to 2.4 free
    grid = OccupancyGrid(data=data, resolution=0.05, origin=(0.0, -2.5))
    x, y = free_spot_near(grid, 2.5, -0.02)
    assert abs(x - 2.5) < 0.06 and 0.3 <= y <= 0.45
    # Deep inside free space, the spot is the point itself (to a cell).
    x, y = free_spot_near(grid, 2.5, 1.2)
    assert math.hypot(x - 2.5, y - 1.2) < 0.05
    # Nothing seen near: no spot.
    assert free_spot_near(grid, 2.5, -2.4, search=1.0) is None
    assert free_spot_near(None, 1.0, 1.0) is None


def test_sees_needs_seen_free_space_and_no_wall_in_between():
    # A 4 m room seen free (x 0-4 m), its east wall mapped at x = 4 m, unknown beyond (outside).
    data = np.full((60, 120), -1, np.int8)  # 6 m x 3 m, origin (0, 0)
    data[:, :80] = 0
    data[:, 80:82] = 100
    grid = OccupancyGrid(data=data, resolution=0.05, origin=(0.0, 0.0))
    door = (2.0, 1.5)
    assert sees(grid, 3.5, 1.5, door)
    assert not sees(grid, 5.0, 1.5, door)  # in unknown space behind the wall
    data[20:40, 50:52] = 100  # a partition at x = 2.5 m between the pose and the door
    assert not sees(grid, 3.5, 1.5, door)
    # The object's own wall (within stop_short of it) does not hide it.
    assert sees(grid, 2.4, 1.5, (2.6, 1.5), stop_short=0.3)
    assert sees(None, 5.0, 1.5, door)
