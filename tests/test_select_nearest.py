from py_trees.common import Status

from reasonnav.behaviors.select_nearest import SelectNearest
from reasonnav.trees.harness import SimHarness


def test_select_nearest_person():
    h = SimHarness("small", start=(6.0, 1.2, 0.0))
    try:
        leaf = SelectNearest("person")
        assert h.run(leaf, max_time=0.2, with_stream=False) == Status.FAILURE
        assert "no person" in leaf.feedback_message
        h.look(1.5)
        assert h.run(SelectNearest("person", name="Again"), max_time=0.2, with_stream=False) == Status.SUCCESS
        assert h.bank.get(h.bb.get("landmark")).category == "person"
    finally:
        h.close()
