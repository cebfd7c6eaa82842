import py_trees
from py_trees.common import Status

from reasonnav.behaviors.checks import CheckGoalKnown, IsCategory, RecordSkill
from reasonnav.trees.harness import SimHarness


def test_is_category_goal_known_and_record_skill():
    h = SimHarness("small", start=(6.0, 1.2, 0.0))
    try:
        h.look(1.5)
        door = h.bank.objects("door")[0]
        assert h.run(IsCategory("door"), max_time=0.2, landmark=door.id, with_stream=False) == Status.SUCCESS
        assert h.bb.get("skill") == "door"
        assert h.run(IsCategory("sign"), max_time=0.2, with_stream=False) == Status.FAILURE
        assert h.run(CheckGoalKnown(), max_time=0.2, with_stream=False) == Status.FAILURE
        h.set_goal("Dr. Lee")
        assert h.run(CheckGoalKnown(name="Known"), max_time=0.2, with_stream=False) == Status.SUCCESS
        assert h.run(RecordSkill("Rec", success=False), max_time=0.2, with_stream=False) == Status.SUCCESS
        assert h.log.of_kind("skill")[-1]["success"] is False
        # A chosen frontier re-extracted under a new id: its skill still runs, at the chosen place.
        h.bb.set("landmark", "frontier_98.00_98.00")
        h.bb.set("landmark_xy", (98.0, 98.0))
        assert h.run(IsCategory("frontier"), max_time=0.2, with_stream=False) == Status.SUCCESS
        assert h.log.of_kind("skill_start")[-1]["position"][:2] == [98.0, 98.0]
        h.bb.set("landmark_xy", None)
        # A chosen frontier explored before its skill started: the record says so.
        h.bb.set("landmark", "frontier_99.00_99.00")
        rec = RecordSkill("Rec", success=False, reason_from=py_trees.behaviours.Success(name="ok"))
        assert h.run(rec, max_time=0.2, with_stream=False) == Status.SUCCESS
        assert "gone from the memory bank" in h.log.of_kind("skill")[-1]["reason"]
    finally:
        h.close()
