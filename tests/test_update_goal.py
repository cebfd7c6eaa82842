from py_trees.common import Status

from reasonnav.behaviors.update_goal import UpdateGoal, floor_of_room, parse_room
from reasonnav.trees.harness import SimHarness


def test_parse_room_and_floor():
    assert parse_room("Dr. Lee's office is room 3027.") == "3027"
    assert parse_room("Sorry, I don't know the answer to that question.") is None
    assert floor_of_room("3027") == 3 and floor_of_room("103") == 1 and floor_of_room("B214") == 2
    assert floor_of_room(None) is None and floor_of_room("7") is None


def test_update_goal_from_a_directory_answer():
    h = SimHarness("small", start=(7.9, 1.2, 0.0), goal="Dr. Lee")
    try:
        h.bb.set("heard", "Dr. Lee is in room 103.")
        assert h.run(UpdateGoal(), max_time=1.0, with_stream=False) == Status.SUCCESS
        assert h.bb.get("goal_room") == "103" and h.bb.get("goal") == "Dr. Lee"
        assert h.bb.get("target_floor") == 1
        h.bb.set("heard", "No idea, sorry.")
        leaf = UpdateGoal(name="No room")
        assert h.run(leaf, max_time=1.0, with_stream=False) == Status.FAILURE
        assert h.bb.get("goal_room") == "103"
    finally:
        h.close()
