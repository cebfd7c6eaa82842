"""Rotate: an in-place turn of the base (used by Scan360 and as a recovery spin)."""

from __future__ import annotations

from py_trees.common import Status

from reasonnav.behaviors.base import RobotBehaviour
from reasonnav.types import NavState


class Rotate(RobotBehaviour):
    """Turn the base in place by ``angle`` radians (positive counter-clockwise).

    Args:
        name: node name.
        angle: radians.
    """

    def __init__(self, name: str = "Rotate", angle: float = 1.5708) -> None:
        super().__init__(name=name)
        self.angle = angle
        self._sent = False

    def initialise(self) -> None:
        """Start the turn."""
        self.robot.rotate(self.angle)
        self._sent = True

    def update(self) -> Status:
        """SUCCESS when the turn ends, FAILURE if it failed."""
        st = self.robot.navigation_status()
        if st.state == NavState.SUCCEEDED:
            self._sent = False
            return Status.SUCCESS
        if st.state in (NavState.FAILED, NavState.CANCELED):
            self._sent = False
            return self.fail(st.reason or st.state.value)
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        """Interrupted: stop turning."""
        if new_status == Status.INVALID and self._sent and self.robot is not None:
            self.robot.cancel()
        self._sent = False
