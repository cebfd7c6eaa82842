"""ApproachCloser: stand ~1.15 m in front of a label or sign, facing it, with the head pointed at it."""

from __future__ import annotations

import math

from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.geometry import camera_height, first_clear, pan_tilt_towards
from reasonnav.behaviors.navigate import NavigateBehaviour
from reasonnav.types import Pose2D


class ApproachCloser(NavigateBehaviour):
    """Move close to a small text plate for reading, then point the head at its 3D position.

    The plate's face normal (perception) gives "in front"; when unknown, the normal of the
    landmark under ``fallback_key`` (the door the label belongs to) is used, else the robot's
    line of sight.

    Args:
        name: node name.
        landmark_key: blackboard key of the plate (``label_id`` for room labels, ``landmark`` for signs).
        distance: metres in front of the plate (None: config.closer_distance; paper: ~1.0-1.3 m).
        fallback_key: blackboard key of a landmark whose normal is used when the plate has none.
        tolerance: metres.
    """

    NEEDS = ("robot", "bank")

    def __init__(
        self,
        name: str = "ApproachCloser",
        landmark_key: str = keys.LABEL_ID,
        distance: float | None = None,
        fallback_key: str | None = keys.LANDMARK,
        tolerance: float | None = 0.25,
    ) -> None:
        self.landmark_key = landmark_key
        self.fallback_key = fallback_key
        self.READS = tuple(k for k in (landmark_key, fallback_key) if k)
        super().__init__(name=name, tolerance=tolerance)
        self.distance = distance
        self._phase = "drive"
        self._t_head = 0.0
        self._attempt = 0
        self._last_plate: str | None = None

    #: (extra distance m, lateral shift m) tried in turn on retries: a person or a wall may block
    #: the straight-in pose.
    CANDIDATES: tuple[tuple[float, float], ...] = ((0.0, 0.0), (0.0, 0.5), (0.0, -0.5), (0.35, 0.0), (0.35, 0.6))

    def compute_goal(self) -> Pose2D | str:
        """The reading pose in front of the plate."""
        lm = self.landmark(self.landmark_key)
        if lm is None:
            return f"no plate {self.read(self.landmark_key)!r} in the memory bank"
        d = self.distance if self.distance is not None else float(self.config.closer_distance)
        normal = lm.normal
        if normal is None and self.fallback_key:
            other = self.landmark(self.fallback_key)
            normal = None if other is None else other.normal
        x, y = lm.xy
        if normal is None:
            pose = self.robot.pose()
            normal = math.atan2(pose.y - y, pose.x - x)
        candidates = []
        for extra, lateral in self.CANDIDATES:
            px = x + (d + extra) * math.cos(normal) - lateral * math.sin(normal)
            py = y + (d + extra) * math.sin(normal) + lateral * math.cos(normal)
            candidates.append(Pose2D(px, py, math.atan2(y - py, x - px)))
        # Skip poses the robot's own map shows blocked (a person standing in front of the plate).
        return first_clear(self.robot.occupancy(), candidates, self._attempt)

    def initialise(self) -> None:
        """Start driving to the reading pose."""
        self._phase = "drive"
        plate = self.read(self.landmark_key)
        self._attempt = self._attempt + 1 if plate == self._last_plate and plate is not None else 0
        self._last_plate = plate
        super().initialise()

    def update(self) -> Status:
        """Drive, then point the head; SUCCESS when the head is on the plate."""
        if self._phase == "drive":
            status = super().update()
            if status != Status.SUCCESS:
                return status
            lm = self.landmark(self.landmark_key)
            if lm is None:
                return self.fail("plate forgotten while approaching")
            pan, tilt = pan_tilt_towards(self.robot.pose(), lm.position, camera_height(self.robot.camera_frame()))
            self.robot.set_pan_tilt(pan, tilt)
            self._phase = "head"
            self._t_head = self.now()
            return Status.RUNNING
        if self.robot.pan_tilt_reached(0.03) or self.now() - self._t_head > 3.0:
            return Status.SUCCESS
        return Status.RUNNING
