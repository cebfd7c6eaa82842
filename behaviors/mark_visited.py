"""MarkVisited: mark the chosen landmark visited (after its skill, whether it succeeded or not)."""

from __future__ import annotations

from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.base import RobotBehaviour


class MarkVisited(RobotBehaviour):
    """Mark ``landmark`` visited; SUCCESS also when it is gone (a floor change cleared the bank).

    Args:
        name: node name.
    """

    READS = (keys.LANDMARK, keys.LANDMARK_XY)
    NEEDS = ("bank",)

    def __init__(self, name: str = "MarkVisited") -> None:
        super().__init__(name=name)

    def update(self) -> Status:
        """Mark it."""
        lm_id = self.read(keys.LANDMARK)
        if lm_id is None:
            return Status.SUCCESS
        try:
            self.bank.mark_visited(lm_id)
            self.feedback_message = f"visited {lm_id}"
        except KeyError:
            xy = self.read(keys.LANDMARK_XY)
            if str(lm_id).startswith("frontier_") and xy is not None:
                # Frontiers are re-extracted from the map (new ids); remember the place instead.
                self.bank.visited_frontiers.append((float(xy[0]), float(xy[1])))
                self.feedback_message = f"visited frontier at ({xy[0]:.1f}, {xy[1]:.1f})"
                return Status.SUCCESS
            self.feedback_message = f"{lm_id} no longer in the bank"
        return Status.SUCCESS
