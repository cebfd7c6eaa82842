"""EpisodeGuard: SUCCESS when the goal label was read; FAILURE at the time limit (robot clock)."""

from __future__ import annotations

from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.base import RobotBehaviour


class EpisodeGuard(RobotBehaviour):
    """Ends the episode: SUCCESS once ``goal_reached``; FAILURE ("timeout") at ``time_limit``.

    Args:
        name: node name.
        time_limit: robot seconds from the first tick (None: config.time_limit).
    """

    READS = (keys.GOAL_REACHED,)

    def __init__(self, name: str = "EpisodeGuard", time_limit: float | None = None) -> None:
        super().__init__(name=name)
        self.time_limit = time_limit
        self.t0: float | None = None
        self.reason = ""

    def initialise(self) -> None:
        """Start the episode clock (once)."""
        if self.t0 is None:
            self.t0 = self.now()

    def update(self) -> Status:
        """Check the goal flag and the clock."""
        if self.read(keys.GOAL_REACHED, False):
            self.reason = "goal reached"
            self.feedback_message = self.reason
            return Status.SUCCESS
        limit = self.time_limit if self.time_limit is not None else float(self.config.time_limit)
        elapsed = self.now() - (self.t0 or 0.0)
        self.feedback_message = f"{elapsed:.0f}/{limit:.0f} s"
        if elapsed >= limit:
            self.reason = "timeout"
            self.feedback_message = f"timeout after {limit:.0f} s"
            return Status.FAILURE
        return Status.RUNNING
