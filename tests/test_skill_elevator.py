import py_trees
from py_trees.common import Status

from reasonnav.skills.elevator import FLOOR_REQUEST, create_elevator_subtree
from reasonnav.trees.harness import SimHarness


def test_elevator_ride_to_the_target_floor_resets_maps():
    # Start a few metres from the elevator at the corridor's east end, goal room 204 (floor 2).
    h = SimHarness("two_floor", start=(9.8, 0.8, 0.0), goal="204")
    try:
        h.look(2.0)
        lift = h.nearest("elevator", (12.0, 1.2), 1.5)
        assert lift is not None, [(lm.id, lm.category) for lm in h.bank.objects()]
        assert h.bb.get("target_floor") == 2
        tree = create_elevator_subtree(h.config)
        status = h.run(tree, max_time=150.0, landmark=lift.id)
        print(py_trees.display.unicode_tree(tree, show_status=True))
        print([d["text"] for d in h.robot.dialogue])
        assert status == Status.SUCCESS
        assert h.robot.floor() == 2 and h.bb.get("floor") == 2
        assert any(d["text"] == FLOOR_REQUEST.format(floor=2) for d in h.robot.dialogue)
        rec = h.log.of_kind("floor_change")[-1]
        assert rec["new"] == 2 and rec["mapper_reset"]
        # Out of the car, on floor 2, with fresh maps: only what was seen since the reset.
        assert h.robot.truth_pose().x < 12.0
        assert all(lm.floor == 2 for lm in h.bank.objects())
    finally:
        h.close()


def test_elevator_skill_refuses_a_ride_to_the_current_floor():
    h = SimHarness("two_floor", start=(9.8, 0.8, 0.0), goal="103")
    try:
        h.look(1.0)
        lift = h.nearest("elevator", (12.0, 1.2), 1.5)
        tree = create_elevator_subtree(h.config)
        assert h.run(tree, max_time=5.0, landmark=lift.id if lift else "elevator_0") == Status.FAILURE
        assert h.robot.floor() == 1
    finally:
        h.close()
