"""Camera head leaves: PanTilt (go to angles), PointHeadAt (look at a landmark), PanTiltSearch."""

from __future__ import annotations

from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.base import RobotBehaviour
from reasonnav.behaviors.geometry import camera_height, pan_tilt_towards
from reasonnav.perception.landmarks import ROOM_LABEL


class PanTilt(RobotBehaviour):
    """Move the head to fixed (pan, tilt) radians; SUCCESS when reached.

    Args:
        name: node name.
        pan: radians, CCW from the base heading.
        tilt: radians, positive up.
        timeout: robot seconds before giving up (FAILURE).
    """

    def __init__(self, name: str = "PanTilt", pan: float = 0.0, tilt: float = 0.0, timeout: float = 5.0) -> None:
        super().__init__(name=name)
        self.pan, self.tilt, self.timeout = pan, tilt, timeout
        self._t0 = 0.0

    def target(self) -> tuple[float, float] | None:
        """The angles to go to (None: nothing to look at)."""
        return (self.pan, self.tilt)

    def initialise(self) -> None:
        """Command the head."""
        self._t0 = self.now()
        tgt = self.target()
        if tgt is not None:
            self.robot.set_pan_tilt(*tgt)

    def update(self) -> Status:
        """SUCCESS once the head is there."""
        if self.target() is None:
            return self.fail("nothing to point at")
        if self.robot.pan_tilt_reached(0.03):
            return Status.SUCCESS
        if self.now() - self._t0 > self.timeout:
            return self.fail("head did not reach its target")
        return Status.RUNNING


class PointHeadAt(PanTilt):
    """Point the camera at the 3D position of the landmark named on the blackboard.

    Args:
        name: node name.
        landmark_key: blackboard key holding the landmark id (``label_id`` for room labels).
        timeout: robot seconds.
    """

    NEEDS = ("robot", "bank")

    def __init__(self, name: str = "PointHeadAt", landmark_key: str = keys.LANDMARK, timeout: float = 5.0) -> None:
        self.landmark_key = landmark_key
        self.READS = (landmark_key,)
        super().__init__(name=name, timeout=timeout)
        self._target: tuple[float, float] | None = None

    def initialise(self) -> None:
        """Compute the angles from the current pose and the landmark position."""
        lm = self.landmark(self.landmark_key)
        if lm is None:
            self._target = None
        else:
            pose = self.robot.pose()
            h = camera_height(self.robot.camera_frame())
            self._target = pan_tilt_towards(pose, lm.position, h)
        super().initialise()

    def target(self) -> tuple[float, float] | None:
        """The computed angles."""
        return self._target


class PanTiltSearch(RobotBehaviour):
    """Sweep the head over a pattern until a ``room_label`` appears near the current door.

    Writes the label's id to ``label_id``. FAILURE when the pattern is exhausted (no label seen).

    Args:
        name: node name.
        pattern: (pan, tilt) radians relative to the base (None: config.pan_pattern).
        dwell: robot seconds per head pose (None: config.dwell).
        radius: metres; a label within this distance of the door belongs to it (None: config).
        category: the auxiliary category searched for.
    """

    READS = (keys.LANDMARK,)
    WRITES = (keys.LABEL_ID,)
    NEEDS = ("robot", "bank")

    def __init__(
        self,
        name: str = "PanTiltSearch",
        pattern: list[tuple[float, float]] | None = None,
        dwell: float | None = None,
        radius: float | None = None,
        category: str = ROOM_LABEL,
    ) -> None:
        super().__init__(name=name)
        self.pattern = pattern
        self.dwell = dwell
        self.radius = radius
        self.category = category
        self._i = 0
        self._t0 = 0.0
        self._arrived = False

    def _pattern(self) -> list[tuple[float, float]]:
        return list(self.pattern if self.pattern is not None else self.config.pan_pattern)

    def _found(self) -> str | None:
        door = self.landmark()
        if door is None or self.bank is None:
            return None
        radius = self.radius if self.radius is not None else self.config.label_search_radius
        best = self.bank.nearest(self.category, door.xy, radius)
        return None if best is None else best.id

    def initialise(self) -> None:
        """Start at the first head pose."""
        self._i = 0
        self._arrived = False
        self._t0 = self.now()
        pan, tilt = self._pattern()[0]
        self.robot.set_pan_tilt(pan, tilt)

    def update(self) -> Status:
        """Check the bank; move through the pattern; FAILURE when done without a label."""
        if self.landmark() is None:
            return self.fail("no door to search around")
        found = self._found()
        if found is not None:
            self.bb.set(keys.LABEL_ID, found)
            self.feedback_message = f"found {found}"
            return Status.SUCCESS
        dwell = self.dwell if self.dwell is not None else self.config.dwell
        if not self._arrived:
            if self.robot.pan_tilt_reached(0.05) or self.now() - self._t0 > 3.0:
                self._arrived = True
                self._t0 = self.now()
            return Status.RUNNING
        if self.now() - self._t0 < dwell:
            return Status.RUNNING
        pattern = self._pattern()
        self._i += 1
        if self._i >= len(pattern):
            self.robot.set_pan_tilt(0.0, 0.0)
            return self.fail(f"no {self.category} within the search pattern ({len(pattern)} head poses)")
        self._arrived = False
        self._t0 = self.now()
        self.robot.set_pan_tilt(*pattern[self._i])
        self.feedback_message = f"pose {self._i + 1}/{len(pattern)}"
        return Status.RUNNING

