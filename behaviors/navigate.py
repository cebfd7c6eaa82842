"""Base of every leaf that drives the base: send a goal in initialise, poll, cancel when interrupted."""

from __future__ import annotations

from py_trees.common import Status

from reasonnav.behaviors.base import RobotBehaviour
from reasonnav.types import NavState, Pose2D


class NavigateBehaviour(RobotBehaviour):
    """Drive to a pose chosen by :meth:`compute_goal` (Nav2's NavigateToPose as a leaf).

    SUCCESS when the robot reports the goal reached; FAILURE with the navigation's reason ("no
    path", "blocked", "timeout" ...) in ``feedback_message``; interrupted -> the goal is cancelled.

    Args:
        name: node name.
        tolerance: goal tolerance, metres (None: the config's approach tolerance).
    """

    def __init__(self, name: str, tolerance: float | None = None) -> None:
        super().__init__(name=name)
        self.tolerance = tolerance
        self.goal: Pose2D | None = None
        self._sent = False

    def compute_goal(self) -> Pose2D | str:
        """The goal pose, or a string saying why there is none."""
        raise NotImplementedError

    def succeeded(self) -> None:
        """Hook called when the goal was reached."""

    def _tolerance(self) -> float:
        return self.tolerance if self.tolerance is not None else float(self.config.approach_tolerance)

    def initialise(self) -> None:
        """Compute the goal and start navigating."""
        self._sent = False
        goal = self.compute_goal()
        if isinstance(goal, str):
            self.goal = None
            self.feedback_message = goal
            return
        self.goal = goal
        self.robot.navigate_to(goal, tolerance=self._tolerance())
        self._sent = True
        self.feedback_message = f"to ({goal.x:.2f}, {goal.y:.2f})"

    def update(self) -> Status:
        """Map the robot's navigation status to a behaviour status."""
        if not self._sent:
            return self.fail(self.feedback_message or "no goal")
        st = self.robot.navigation_status()
        if st.state == NavState.SUCCEEDED:
            self._sent = False
            self.succeeded()
            return Status.SUCCESS
        if st.state in (NavState.FAILED, NavState.CANCELED):
            self._sent = False
            reason = st.reason or st.state.value
            return self.fail(reason, goal=self.goal)
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        """Interrupted by a higher priority: cancel the goal this leaf sent."""
        if new_status == Status.INVALID and self._sent and self.robot is not None:
            self.robot.cancel()
            self.log.write("nav_cancelled", leaf=self.name, goal=self.goal)
        self._sent = False


class NavigateToPose(NavigateBehaviour):
    """Drive to a fixed pose (given at construction; for tests and scripted moves).

    Args:
        name: node name.
        goal: target pose, map frame.
        tolerance: metres.
    """

    def __init__(self, name: str, goal: Pose2D, tolerance: float | None = None) -> None:
        super().__init__(name=name, tolerance=tolerance)
        self.target = goal

    def compute_goal(self) -> Pose2D | str:
        """The fixed goal."""
        return self.target

