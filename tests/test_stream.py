from py_trees.common import Status

from reasonnav.behaviors.stream import LowLevelStream
from reasonnav.trees.harness import SimHarness


def test_low_level_stream_fills_the_bank_and_refreshes_frontiers():
    h = SimHarness("small", start=(6.0, 1.2, 0.0))
    try:
        leaf = LowLevelStream()
        assert h.run(leaf, max_time=3.0, with_stream=False) == Status.RUNNING
        assert leaf.frames >= 10
        cats = {lm.category for lm in h.bank.objects()}
        assert "door" in cats
        assert h.bank.frontiers, "frontiers refreshed from the robot's map"
        assert all(f.floor == 1 for f in h.bank.frontiers)
    finally:
        h.close()
