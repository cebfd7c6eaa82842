import py_trees
from py_trees.common import Status

from reasonnav.behaviors.choose_landmark import refresh_frontiers
from reasonnav.behaviors.wait_for import WaitFor
from reasonnav.skills.frontier import create_frontier_subtree
from reasonnav.trees.harness import SimHarness
from reasonnav.types import NavState


def _known(h) -> int:
    return int((h.robot.occupancy().data >= 0).sum())


def test_frontier_subtree_grows_the_explored_area_and_interruption_cancels():
    h = SimHarness("small", start=(1.0, 1.2, 0.0))
    try:
        h.look(1.0)
        assert refresh_frontiers(h.robot, h.bank) > 0
        # The frontier farthest east (down the corridor).
        target = max(h.bank.frontiers, key=lambda f: f.xy[0])
        before = _known(h)
        tree = create_frontier_subtree(h.config)
        assert h.run(tree, max_time=60.0, landmark=target.id) == Status.SUCCESS
        print(py_trees.display.unicode_tree(tree, show_status=True))
        after = _known(h)
        assert after > before * 1.2, (before, after)
        assert h.robot.pose().distance_to(target.xy) < 1.0

        # An interrupted skill (a higher priority fires) cancels its navigation goal.
        refresh_frontiers(h.robot, h.bank)
        far = max(h.bank.frontiers, key=lambda f: h.robot.pose().distance_to(f.xy))
        par = py_trees.composites.Parallel(
            name="Priority", policy=py_trees.common.ParallelPolicy.SuccessOnOne(),
            children=[WaitFor(name="Goal seen", duration=1.5), create_frontier_subtree(h.config)],
        )
        h.run(par, max_time=10.0, landmark=far.id, with_stream=False)
        assert par.status == Status.SUCCESS
        assert h.robot.navigation_status().state == NavState.CANCELED
        assert h.log.of_kind("nav_cancelled")
    finally:
        h.close()
