"""Small condition / bookkeeping leaves used by the root: category checks and skill outcomes."""

from __future__ import annotations

from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.base import RobotBehaviour


class IsCategory(RobotBehaviour):
    """SUCCESS when the chosen landmark is of ``category`` (dispatch to a skill subtree).

    Args:
        category: landmark category.
    """

    READS = (keys.LANDMARK, keys.LANDMARK_XY)
    WRITES = (keys.SKILL,)
    NEEDS = ("bank",)

    def __init__(self, category: str) -> None:
        super().__init__(name=f"Is {category}?")
        self.category = category

    def update(self) -> Status:
        """Compare the category; record the skill starting."""
        lm = self.landmark()
        lm_id = self.read(keys.LANDMARK)
        if lm is None and self.category == "frontier" and str(lm_id).startswith("frontier_") \
                and self.read(keys.LANDMARK_XY) is not None:
            # Frontiers are re-extracted every second (new ids): the chosen place still stands.
            xy = self.read(keys.LANDMARK_XY)
            self.bb.set(keys.SKILL, self.category)
            self.log.write("skill_start", skill=self.category, landmark=lm_id, position=[xy[0], xy[1], 0.0])
            return Status.SUCCESS
        if lm is None or lm.category != self.category:
            return Status.FAILURE
        self.bb.set(keys.SKILL, self.category)
        self.log.write("skill_start", skill=self.category, landmark=lm.id, position=lm.position)
        return Status.SUCCESS


class RecordSkill(RobotBehaviour):
    """Record the outcome of the skill that just ran; always SUCCESS so the loop continues.

    Args:
        name: node name.
        success: the outcome this node records (the root puts a success and a failure recorder).
    """

    READS = (keys.LANDMARK, keys.SKILL)
    NEEDS = ()

    def __init__(self, name: str, success: bool, reason_from: object = None) -> None:
        super().__init__(name=name)
        self.success = success
        self.reason_from = reason_from

    def update(self) -> Status:
        """Write a ``skill`` record."""
        reason = ""
        if not self.success and self.reason_from is not None:
            reason = _last_failure(self.reason_from)
            if not reason and self.bank is not None and self.landmark() is None:
                reason = f"landmark {self.read(keys.LANDMARK)} is gone from the memory bank (explored meanwhile)"
        self.log.write("skill", skill=self.read(keys.SKILL), landmark=self.read(keys.LANDMARK), success=self.success,
                       reason=reason)
        return Status.SUCCESS


def _last_failure(root: object) -> str:
    """The feedback message of the deepest failed leaf under ``root``."""
    msg = ""
    for node in root.iterate():  # type: ignore[attr-defined]
        if node.status == Status.FAILURE and not node.children and node.feedback_message:
            msg = f"{node.name}: {node.feedback_message}"
    return msg


class CheckGoalKnown(RobotBehaviour):
    """SUCCESS when a goal (room or name) is on the blackboard."""

    READS = (keys.GOAL, keys.GOAL_ROOM)
    NEEDS = ()

    def __init__(self, name: str = "Goal known?") -> None:
        super().__init__(name=name)

    def update(self) -> Status:
        """Check."""
        return Status.SUCCESS if (self.read(keys.GOAL) or self.read(keys.GOAL_ROOM)) else Status.FAILURE
