from py_trees.common import Status

from reasonnav.behaviors.mark_visited import MarkVisited
from reasonnav.trees.harness import SimHarness


def test_mark_visited_object_frontier_and_missing():
    h = SimHarness("small", start=(6.0, 1.2, 0.0))
    try:
        h.look(1.5)
        door = h.bank.objects("door")[0]
        assert h.run(MarkVisited(), max_time=0.2, landmark=door.id, with_stream=False) == Status.SUCCESS
        assert h.bank.get(door.id).visited
        assert h.bank.get(door.id).json_name().startswith("Visited_")
        h.bank.set_frontiers([(1.0, 1.2)], floor=1)
        fid = h.bank.frontiers[0].id
        assert h.run(MarkVisited(name="Frontier"), max_time=0.2, landmark=fid, with_stream=False) == Status.SUCCESS
        assert (1.0, 1.2) in h.bank.visited_frontiers
        # Gone after a floor change: still SUCCESS, the loop goes on.
        leaf = MarkVisited(name="Gone")
        assert h.run(leaf, max_time=0.2, landmark="door_999", with_stream=False) == Status.SUCCESS
        assert "no longer" in leaf.feedback_message
    finally:
        h.close()
