from py_trees.common import Status

from reasonnav.behaviors.episode_guard import EpisodeGuard
from reasonnav.trees.harness import SimHarness


def test_episode_guard_success_and_timeout_on_robot_clock():
    h = SimHarness("small", start=(6.0, 1.2, 0.0), tick=0.5)
    try:
        guard = EpisodeGuard(time_limit=5.0)
        t0 = h.robot.clock()
        assert h.run(guard, max_time=20.0, with_stream=False) == Status.FAILURE
        assert guard.reason == "timeout"
        assert 5.0 <= h.robot.clock() - t0 <= 5.6
        h.bb.set("goal_reached", True)
        ok = EpisodeGuard(name="Reached", time_limit=5.0)
        assert h.run(ok, max_time=2.0, with_stream=False) == Status.SUCCESS
        assert ok.reason == "goal reached"
    finally:
        h.close()
