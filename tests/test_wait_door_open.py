import numpy as np
from py_trees.common import Status

from reasonnav.behaviors.press_button import PressButton
from reasonnav.behaviors.wait_door_open import WaitDoorOpen, centre_depth
from reasonnav.behaviors.wait_for import ClockTimeout
from reasonnav.trees.harness import SimHarness
from reasonnav.types import CameraFrame


def test_centre_depth_counts_inf_as_far():
    depth = np.full((40, 40), 1.0, dtype=np.float32)
    frame = CameraFrame(rgb=np.zeros((40, 40, 3), np.uint8), depth=depth, intrinsics=(20, 20, 20, 20),
                        world_T_cam=np.eye(4), stamp=0.0)
    assert centre_depth(frame) == 1.0
    depth[10:30, 5:35] = np.inf
    assert centre_depth(frame) > 100


def test_wait_for_the_elevator_door_by_depth():
    h = SimHarness("two_floor", start=(11.3, 1.2, 0.0))
    try:
        # Closed door: the wait is bounded by the robot clock and fails.
        closed = ClockTimeout("Bounded", WaitDoorOpen(name="Closed door"), duration=3.0)
        assert h.run(closed, max_time=10.0, with_stream=False) == Status.FAILURE
        assert closed.decorated.depth < 2.0
        assert h.run(PressButton(), max_time=1.0, with_stream=False) == Status.SUCCESS
        t0 = h.robot.clock()
        leaf = WaitDoorOpen()
        assert h.run(leaf, max_time=30.0, with_stream=False) == Status.SUCCESS
        print(leaf.feedback_message)
        assert leaf.depth > 2.0
        assert h.robot.clock() - t0 < 15.0
        car = h.robot.elevators.car("E1")
        assert car.door_open_fraction > 0.5
    finally:
        h.close()
