"""Clock-driven waiting: a WaitFor leaf and a ClockTimeout decorator (robot clock, not wall time).

``py_trees.timers.Timer`` and ``decorators.Timeout`` use wall time; in simulation the robot clock
runs at its own rate, so these read ``robot.clock()``.
"""

from __future__ import annotations

from collections.abc import Callable

import py_trees
from py_trees.common import Status

from reasonnav.behaviors.base import RobotBehaviour


class WaitFor(RobotBehaviour):
    """RUNNING for ``duration`` robot seconds, then SUCCESS.

    Args:
        name: node name.
        duration: robot seconds.
    """

    def __init__(self, name: str = "WaitFor", duration: float = 1.0) -> None:
        super().__init__(name=name)
        self.duration = duration
        self._t0 = 0.0

    def initialise(self) -> None:
        """Start the timer on the robot clock."""
        self._t0 = self.now()

    def update(self) -> Status:
        """SUCCESS once the duration elapsed."""
        elapsed = self.now() - self._t0
        self.feedback_message = f"{elapsed:.1f}/{self.duration:.1f} s"
        return Status.SUCCESS if elapsed >= self.duration - 1e-9 else Status.RUNNING


class WaitUntil(RobotBehaviour):
    """RUNNING until ``predicate(robot)`` is true, then SUCCESS (wrap it in ClockTimeout to bound it).

    Args:
        name: node name.
        predicate: called with the robot each tick.
    """

    def __init__(self, name: str, predicate: Callable[[object], bool]) -> None:
        super().__init__(name=name)
        self.predicate = predicate

    def update(self) -> Status:
        """SUCCESS once the predicate holds."""
        return Status.SUCCESS if self.predicate(self.robot) else Status.RUNNING


class ClockTimeout(py_trees.decorators.Decorator):
    """FAILURE if the child is still RUNNING after ``duration`` robot seconds (child interrupted).

    Args:
        name: node name.
        child: the decorated behaviour.
        duration: robot seconds.
    """

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, duration: float) -> None:
        super().__init__(name=name, child=child)
        self.duration = duration
        self.robot: object = None
        self._t0 = 0.0

    def setup(self, **kwargs: object) -> None:
        """Take the robot (its clock)."""
        self.robot = kwargs.get("robot")
        if self.robot is None:
            from reasonnav.behaviors.base import SetupError

            raise SetupError(f"ClockTimeout {self.name!r} needs setup(robot=...)")

    def initialise(self) -> None:
        """Start the clock."""
        self._t0 = float(self.robot.clock())  # type: ignore[attr-defined]

    def update(self) -> Status:
        """The child's status, or FAILURE once the time is up."""
        elapsed = float(self.robot.clock()) - self._t0  # type: ignore[attr-defined]
        if self.decorated.status == Status.RUNNING and elapsed >= self.duration:
            self.feedback_message = f"timed out after {self.duration:.1f} s"
            self.decorated.stop(Status.INVALID)
            return Status.FAILURE
        self.feedback_message = f"{elapsed:.1f}/{self.duration:.1f} s"
        return self.decorated.status
