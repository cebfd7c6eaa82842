import math

from py_trees.common import Status

from reasonnav.behaviors.elevator_moves import EnterElevator, ExitElevator, NeedsRide
from reasonnav.perception.landmarks import Landmark
from reasonnav.trees.harness import SimHarness


def test_needs_ride_and_enter_exit_goals():
    h = SimHarness("two_floor", start=(11.3, 1.2, 0.0), goal="103")
    try:
        leaf = NeedsRide()
        assert h.run(leaf, max_time=0.2, with_stream=False) == Status.FAILURE
        assert "already on floor 1" in leaf.feedback_message
        h.set_goal("204")
        assert h.run(NeedsRide(name="Ride"), max_time=0.2, with_stream=False) == Status.SUCCESS
        # The geometry: inside = behind the door against its normal, outside = along it.
        lm = h.bank.upsert(Landmark(id="elevator_0", category="elevator", position=(12.1, 1.2, 1.2), floor=1,
                                    normal=math.pi))
        h.bb.set("landmark", lm.id)
        enter, leave = EnterElevator(), ExitElevator()
        for b in (enter, leave):
            b.setup(robot=h.robot, bank=h.bank)
        g_in, g_out = enter.compute_goal(), leave.compute_goal()
        assert g_in.x > 12.5 and abs(g_in.y - 1.2) < 1e-6 and abs(g_in.yaw) < 1e-6
        assert g_out.x < 11.0 and abs(abs(g_out.yaw) - math.pi) < 1e-6
    finally:
        h.close()
