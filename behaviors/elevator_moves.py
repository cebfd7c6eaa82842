"""Elevator moves: enter the car through its door, leave it, and check a ride is needed."""

from __future__ import annotations

import math

from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.base import RobotBehaviour
from reasonnav.behaviors.geometry import first_clear
from reasonnav.behaviors.navigate import NavigateBehaviour
from reasonnav.types import Pose2D, wrap_angle


def _door_normal(lm: object, robot: Pose2D) -> float:
    """The elevator door's outward normal (toward the corridor); from the robot's side if unknown."""
    normal = getattr(lm, "normal", None)
    if normal is not None:
        return float(normal)
    x, y = lm.xy  # type: ignore[attr-defined]
    return math.atan2(robot.y - y, robot.x - x)


class EnterElevator(NavigateBehaviour):
    """Drive through the open door to ``depth`` metres inside the car, facing in.

    Args:
        name: node name.
        depth: metres past the door plane.
    """

    READS = (keys.LANDMARK,)
    NEEDS = ("robot", "bank")

    def __init__(self, name: str = "Enter elevator", depth: float = 1.0) -> None:
        super().__init__(name=name, tolerance=0.3)
        self.depth = depth
        self.entry: Pose2D | None = None

    def compute_goal(self) -> Pose2D | str:
        """A point inside the car behind the door."""
        lm = self.landmark()
        if lm is None:
            return "no elevator in the memory bank"
        n = _door_normal(lm, self.robot.pose())
        x, y = lm.xy
        return Pose2D(x - self.depth * math.cos(n), y - self.depth * math.sin(n), wrap_angle(n + math.pi))


class ExitElevator(NavigateBehaviour):
    """Leave the car: drive to ``distance`` metres outside the door (same footprint on every floor).

    The elevator landmark was seen on the old floor; the car and its door are at the same place
    on every floor it serves, so the same landmark gives the way out.

    Args:
        name: node name.
        distance: metres in front of the door.
    """

    READS = (keys.LANDMARK,)
    NEEDS = ("robot", "bank")

    #: (extra metres out, metres to the side) tried in turn when the first spot is blocked.
    CANDIDATES: tuple[tuple[float, float], ...] = ((0.0, 0.0), (0.0, 0.9), (0.0, -0.9), (0.8, 0.0), (0.8, 0.9),
                                                   (0.8, -0.9))

    def __init__(self, name: str = "Exit elevator", distance: float = 1.3) -> None:
        super().__init__(name=name, tolerance=0.35)
        self.distance = distance
        self._attempt = 0

    def initialise(self) -> None:
        """Each new attempt (a retry after a recovery) tries the next clear spot."""
        self._attempt += 1
        super().initialise()

    def compute_goal(self) -> Pose2D | str:
        """A point outside the door, facing out; one the robot's map shows clear (people wait there)."""
        lm = self.landmark()
        if lm is None:
            return "elevator forgotten"
        n = _door_normal(lm, self.robot.pose())
        x, y = lm.xy
        c, s = math.cos(n), math.sin(n)
        poses = [
            Pose2D(x + (self.distance + out) * c - side * s, y + (self.distance + out) * s + side * c, n)
            for out, side in self.CANDIDATES
        ]
        return first_clear(self.robot.occupancy(), poses, self._attempt - 1)


class NeedsRide(RobotBehaviour):
    """SUCCESS when the goal is on another floor than the robot's (``target_floor`` known).

    Args:
        name: node name.
    """

    READS = (keys.TARGET_FLOOR,)

    def __init__(self, name: str = "Goal on another floor?") -> None:
        super().__init__(name=name)

    def update(self) -> Status:
        """Compare floors."""
        target = self.read(keys.TARGET_FLOOR)
        if target is None:
            return self.fail("goal floor unknown")
        if int(target) == int(self.robot.floor()):
            return self.fail(f"already on floor {target}")
        return Status.SUCCESS


class OnFloor(RobotBehaviour):
    """SUCCESS once the robot reports being on ``target_floor``; FAILURE otherwise."""

    READS = (keys.TARGET_FLOOR,)

    def __init__(self, name: str = "On target floor?") -> None:
        super().__init__(name=name)

    def update(self) -> Status:
        """Compare floors."""
        target = self.read(keys.TARGET_FLOOR)
        if target is not None and int(self.robot.floor()) == int(target):
            return Status.SUCCESS
        return self.fail(f"on floor {self.robot.floor()}, wanted {target}")
