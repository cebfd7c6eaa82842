"""SelectNearest: choose the nearest landmark of a category without the decider (start-up task)."""

from __future__ import annotations

from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.base import RobotBehaviour


class SelectNearest(RobotBehaviour):
    """Write the id of the nearest ``category`` landmark to ``landmark``; FAILURE if there is none.

    Args:
        category: e.g. ``"person"``.
        name: node name.
    """

    WRITES = (keys.LANDMARK,)
    NEEDS = ("robot", "bank")

    def __init__(self, category: str, name: str | None = None) -> None:
        super().__init__(name=name or f"Nearest {category}")
        self.category = category

    def update(self) -> Status:
        """Pick it."""
        pose = self.robot.pose()
        lm = self.bank.nearest(self.category, (pose.x, pose.y))
        if lm is None:
            return self.fail(f"no {self.category} seen yet")
        self.bb.set(keys.LANDMARK, lm.id)
        self.feedback_message = lm.id
        return Status.SUCCESS
