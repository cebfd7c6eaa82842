from py_trees.common import Status

from reasonnav.behaviors.reset_maps import ResetMaps
from reasonnav.trees.harness import SimHarness
from reasonnav.trees.runner import TreeRunner


def test_reset_maps_clears_bank_tracks_and_map_and_records_floor():
    h = SimHarness("small", start=(6.0, 1.2, 0.0), config=None)
    try:
        h.bank.hidden_categories = {"sign", "person"}
        h.look(2.0)
        assert h.bank.objects()
        known_before = int((h.robot.occupancy().data >= 0).sum())
        assert known_before > 100
        leaf = ResetMaps()
        runner = TreeRunner(leaf, h.robot, log=h.log, **h.shared())
        runner.tree.tick()  # one tick, no world step: the next scan has not arrived yet
        assert leaf.status == Status.SUCCESS
        assert h.bank.objects() == [] and h.bank.frontiers == []
        assert h.bank.hidden_categories == {"sign", "person"}  # the ablation survives a floor change
        assert int((h.robot.occupancy().data >= 0).sum()) < known_before / 2
        assert h.bb.get("floor") == 1
        rec = h.log.of_kind("floor_change")[-1]
        assert rec["new"] == 1 and rec["mapper_reset"] is True
    finally:
        h.close()
