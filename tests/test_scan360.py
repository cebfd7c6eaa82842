import math

import pytest
from py_trees.common import Status

from reasonnav.behaviors.scan360 import Scan360
from reasonnav.trees.harness import SimHarness


def test_scan360_turns_a_full_circle_and_finds_landmarks_behind():
    h = SimHarness("small", start=(6.0, 1.2, 0.0))
    try:
        h.look(1.0)
        before = {lm.id for lm in h.bank.objects()}
        yaw0 = h.robot.pose().yaw
        leaf = Scan360(steps=4, dwell=0.6)
        assert h.run(leaf, max_time=30.0) == Status.SUCCESS
        print(h.runner.ascii())
        after = {lm.id for lm in h.bank.objects()}
        assert len(after) > len(before)
        assert abs(math.remainder(h.robot.pose().yaw - yaw0, 2 * math.pi)) < 0.15
        # Looking west and south it must have seen doors 101/102 side objects it could not see facing east.
        assert h.nearest("door", (3.0, 2.5), 1.0) is not None or h.nearest("door", (3.0, -0.1), 1.0) is not None
    finally:
        h.close()


def test_scan360_rejects_unknown_mode():
    with pytest.raises(ValueError, match="mode"):
        Scan360(mode="wheels")
