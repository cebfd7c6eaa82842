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


#: Blackboard key (in :data:`keys.NAMESPACE`): the robot went into an elevator car during this ride
#: and has not left it yet, so a failed ride must get it out before the tree goes on.
IN_CAR = "elevator_in_car"


class MarkInCar(RobotBehaviour):
    """Set (or clear) the in-car flag; always SUCCESS.

    Args:
        name: node name.
        inside: the value to record.
    """

    WRITES = (IN_CAR,)

    def __init__(self, name: str = "Mark in car", inside: bool = True) -> None:
        super().__init__(name=name)
        self.inside = inside

    def update(self) -> Status:
        """Record."""
        self.bb.set(IN_CAR, self.inside)
        return Status.SUCCESS


class InCar(RobotBehaviour):
    """SUCCESS when the in-car flag is set (the robot entered a car and has not left it)."""

    READS = (IN_CAR,)

    def __init__(self, name: str = "Inside the car?") -> None:
        super().__init__(name=name)

    def update(self) -> Status:
        """Read the flag."""
        return Status.SUCCESS if self.read(IN_CAR, False) else self.fail("not inside a car")


class OpenCarDoors(RobotBehaviour):
    """Press the button of the floor the car stands at: its doors open (or stay open).

    FAILURE when no button could be pressed (the clean-up goes on anyway: the doors may be open).
    """

    def __init__(self, name: str = "Open the doors") -> None:
        super().__init__(name=name)

    def update(self) -> Status:
        """Press once."""
        target = f"floor:{int(self.robot.floor())}"
        ok = bool(self.robot.press(target))
        self.log.write("press", button=target, pressed=ok, why="leave the car after a failed ride")
        return Status.SUCCESS if ok else self.fail(f"no reachable {target!r} button inside the car")


class FloorChanged(RobotBehaviour):
    """SUCCESS when the robot is on another floor than the one its maps were made on."""

    READS = (keys.FLOOR,)

    def __init__(self, name: str = "Floor changed?") -> None:
        super().__init__(name=name)

    def update(self) -> Status:
        """Compare the robot's floor with the recorded one."""
        mapped = self.read(keys.FLOOR)
        if mapped is not None and int(mapped) != int(self.robot.floor()):
            return Status.SUCCESS
        return self.fail("same floor")


class NoteRideFailure(RobotBehaviour):
    """Note why ``ride`` failed (its deepest failed step), first thing after it failed; SUCCESS.

    Ticked right after the ride fails, while its children still hold their statuses (a Selector
    invalidates them on its next tick).

    Args:
        ride: the ride's subtree.
        name: node name.
    """

    def __init__(self, ride: object, name: str = "Why did the ride fail?") -> None:
        super().__init__(name=name)
        self.ride = ride
        self.reason = ""

    def update(self) -> Status:
        """Find the reason."""
        self.reason = "the ride did not complete"
        for node in self.ride.iterate():  # type: ignore[attr-defined] - children before parents
            if node is not self.ride and node.status == Status.FAILURE and node.feedback_message:
                self.reason = f"{node.name}: {node.feedback_message}"  # the deepest failed step says most
                break
        self.feedback_message = self.reason
        return Status.SUCCESS


class RideFailed(RobotBehaviour):
    """Record a failed elevator ride with its reason (from ``note``) and FAIL with it.

    Args:
        note: the :class:`NoteRideFailure` ticked when the ride failed.
        name: node name.
    """

    READS = (IN_CAR,)

    def __init__(self, note: NoteRideFailure, name: str = "Ride failed") -> None:
        super().__init__(name=name)
        self.note = note

    def update(self) -> Status:
        """Log ``elevator_ride_failed`` and return FAILURE."""
        reason = self.note.reason or "the ride did not complete"
        inside = bool(self.read(IN_CAR, False))
        pose = self.robot.pose()
        self.log.write("elevator_ride_failed", reason=reason, still_in_car=inside, floor=int(self.robot.floor()),
                       x=round(pose.x, 2), y=round(pose.y, 2))
        where = "the robot is still in the car" if inside else "the robot is out of the car"
        return self.fail(f"elevator ride failed: {reason}; {where}")
