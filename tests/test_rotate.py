import math

from py_trees.common import Status

from reasonnav.behaviors.rotate import Rotate
from reasonnav.trees.harness import SimHarness


def test_rotate_turns_in_place():
    h = SimHarness("small", start=(6.0, 1.2, 0.0))
    try:
        assert h.run(Rotate(angle=math.pi / 2), max_time=10.0, with_stream=False) == Status.SUCCESS
        pose = h.robot.pose()
        assert abs(math.remainder(pose.yaw - math.pi / 2, 2 * math.pi)) < 0.2
        assert pose.distance_to((6.0, 1.2)) < 0.05
    finally:
        h.close()
