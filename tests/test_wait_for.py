import py_trees
from py_trees.common import Status

from reasonnav.behaviors.wait_for import ClockTimeout, WaitFor, WaitUntil
from reasonnav.trees.harness import SimHarness


def test_wait_for_and_timeout_use_the_robot_clock():
    h = SimHarness("small", start=(6.0, 1.2, 0.0), tick=0.5)
    try:
        t0 = h.robot.clock()
        assert h.run(WaitFor(duration=3.0), max_time=10.0, with_stream=False) == Status.SUCCESS
        assert 3.0 <= h.robot.clock() - t0 <= 3.6

        child = py_trees.behaviours.Running(name="Forever")
        timeout = ClockTimeout("Bounded", child, duration=2.0)
        t0 = h.robot.clock()
        assert h.run(timeout, max_time=10.0, with_stream=False) == Status.FAILURE
        assert 2.0 <= h.robot.clock() - t0 <= 2.6
        assert child.status == Status.INVALID
        assert "timed out" in timeout.feedback_message

        ok = ClockTimeout("Quick", py_trees.behaviours.Success(name="Done"), duration=2.0)
        assert h.run(ok, max_time=5.0, with_stream=False) == Status.SUCCESS

        until = WaitUntil("Clock past 20 s", lambda robot: robot.clock() > 20.0)
        assert h.run(until, max_time=30.0, with_stream=False) == Status.SUCCESS
        assert h.robot.clock() > 20.0
    finally:
        h.close()
