import py_trees
from py_trees.common import Status

from reasonnav.behaviors.navigate import NavigateToPose
from reasonnav.behaviors.recovery import create_recovery, spin_recovery
from reasonnav.eplog import format_recoveries, recovery_counts
from reasonnav.trees.harness import SimHarness
from reasonnav.types import Pose2D


class CountingFailure(py_trees.behaviour.Behaviour):
    def __init__(self, name):
        super().__init__(name=name)
        self.runs = 0

    def update(self):
        self.runs += 1
        return Status.FAILURE


def test_recovery_bounded_retries_then_failure_and_success_path():
    h = SimHarness("small", start=(6.0, 1.2, 0.0))
    try:
        # A goal far outside the mapped building cannot be planned to ("no path"): bounded retries.
        main = NavigateToPose(name="Off the map", goal=Pose2D(200.0, 200.0, 0.0), tolerance=0.05)
        spin = CountingFailure("Recovery probe")
        recovery = py_trees.composites.Sequence(
            name="Spin then probe", memory=True,
            children=[spin_recovery(wait=0.2), py_trees.decorators.FailureIsSuccess(name="probe", child=spin)],
        )
        tree = create_recovery(main, recovery, retries=2)
        assert h.run(tree, max_time=120.0) == Status.FAILURE
        print(py_trees.display.unicode_tree(tree, show_status=True))
        fails = [r for r in h.log.of_kind("leaf_failure") if r["leaf"] == "Off the map"]
        assert len(fails) == 3  # first attempt + 2 retries
        assert spin.runs == 2  # the recovery ran before each retry, not after the last failure
        # Every retry is on the record (nothing degrades silently): subtree, what failed, attempt.
        retries = h.log.of_kind("retry")
        assert [(r["subtree"], r["failed"], r["recovery"], r["attempt"]) for r in retries] == [
            ("Off the map (recovery)", "Off the map", "Spin then probe", 2),
            ("Off the map (recovery)", "Off the map", "Spin then probe", 3),
        ]
        assert recovery_counts(h.log.records) == {"Off the map (recovery)": 2}
        assert format_recoveries(recovery_counts(h.log.records)) == "2 (Off the map (recovery) 2)"

        ok = create_recovery(NavigateToPose(name="Along the corridor", goal=Pose2D(7.0, 1.2, 0.0)),
                             spin_recovery(), retries=2)
        assert h.run(ok, max_time=30.0) == Status.SUCCESS
        assert h.robot.pose().distance_to((7.0, 1.2)) < 0.4
        assert len(h.log.of_kind("retry")) == 2  # no retry for a first-time success
    finally:
        h.close()
