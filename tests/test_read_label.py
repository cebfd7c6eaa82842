from py_trees.common import Status

from reasonnav.behaviors.approach_closer import ApproachCloser
from reasonnav.behaviors.pan_tilt import PanTiltSearch
from reasonnav.behaviors.read_label import ReadLabel, normalise_label
from reasonnav.trees.harness import SimHarness


def test_normalise_label():
    assert normalise_label("Room 3027") == "3027"
    assert normalise_label(" b214 ") == "B214"
    assert normalise_label(103) == "103"


def test_read_label_from_pixels_attaches_and_checks_goal():
    h = SimHarness("small", start=(2.6, 1.0, 90.0), goal="101")
    try:
        h.look(1.5)
        door = h.nearest("door", (3.0, 2.5), 1.0)
        assert h.run(PanTiltSearch(), max_time=20.0, landmark=door.id) == Status.SUCCESS
        assert h.run(ApproachCloser(), max_time=25.0) == Status.SUCCESS
        leaf = ReadLabel()
        t0 = h.robot.clock()
        assert h.run(leaf, max_time=20.0) == Status.SUCCESS
        print(h.runner.ascii())
        # Modelled decision latency (2 s) elapsed on the robot clock.
        assert h.robot.clock() - t0 >= 2.0
        assert h.bank.get(door.id).info["label"] == "101"
        assert h.bb.get("goal_reached") is True
        assert h.log.of_kind("backend_call")[-1]["record"]["kind"] == "read_label"

        # Same plate, another goal: attached but not the goal.
        h.bb.set("goal_reached", False)
        h.set_goal("103")
        assert h.run(ReadLabel(name="Read again"), max_time=20.0) == Status.SUCCESS
        assert h.bb.get("goal_reached") is False
    finally:
        h.close()
