"""ConfirmSighting: the chosen landmark is still detected from close by, or the skill stops early.

An open-vocabulary detector also reports things that are not there (the paper's "incorrect
detection", its most common real-world failure: wall or window panels as doors, posters as
signs). Three hits of the tracker can come from such reports; standing in front of the object,
a real one is detected again within a few frames, a false one is not. Checking that costs a
robot second or two instead of a whole label search (seven head poses) at a door that is not
there.

From close by a door fills the frame and its box scores low, while its room-label plate beside it
is still detected well (nosigns A106 from 1.3 m: facing the door's true bearing, the door passed the
score threshold in 2 of 10 frames and its plate in 9; 12 degrees off it, neither passed in any), so
for a door a plate detected within
``plate_radius`` of it confirms it too (a wall panel has no plate). And the robot faces where it
believes the landmark is: with its pose estimate drifted (0.34 m there), a door 1.3 m away can lie
at the frame's edge. So once ``seconds`` have passed without a detection, the head turns ``sweep``
radians towards the side the landmark lies on for ``sweep_seconds`` more, and from then on a plate
seen beside a door also confirms it. Both act only where the check would have failed.
"""

from __future__ import annotations

import math

from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.base import RobotBehaviour
from reasonnav.behaviors.geometry import pan_tilt_towards
from reasonnav.perception.landmarks import DOOR, ROOM_LABEL, Landmark
from reasonnav.types import wrap_angle


class ConfirmSighting(RobotBehaviour):
    """SUCCESS when the landmark was detected often, lately, or again within ``seconds`` (or the sweep).

    Uses the landmark's ``hits`` and ``last_seen`` (robot clock, written by the tracker on every
    matched detection), so it needs the low-level stream to run alongside; the head stays where
    it is (after an approach, facing the object). Only a landmark with few detections is
    questioned: a false report reaches the tracker's 3 hits by chance and rarely many more,
    while a real door seen on the way in collects tens (a real door, 3005 of the hospital, was
    once not re-detected within 3 s from 1.4 m, face on; the cause is not pinned down, likely a
    box filling the frame scored below the 0.3 threshold).

    Args:
        name: node name.
        seconds: robot seconds to wait for a new detection (default 2.0: 10 stream frames at 5 Hz).
        recent: a detection this many seconds before the leaf starts counts (default 1.0).
        max_hits: landmarks detected more often than this pass without a check (default 6).
        plate_radius: metres; once ``seconds`` have passed, a room label seen this close to a door
            (since the check began, or ``recent``) confirms the door (default 1.5; 0 turns it off).
        sweep: radians the head turns towards the landmark's side when ``seconds`` pass without a
            detection (default 0.3; 0 turns it off).
        sweep_seconds: robot seconds to wait with the head turned (default 1.5).
    """

    READS = (keys.LANDMARK,)
    NEEDS = ("robot", "bank")

    def __init__(self, name: str = "ConfirmSighting", seconds: float = 2.0, recent: float = 1.0,
                 max_hits: int = 6, plate_radius: float = 1.5, sweep: float = 0.3,
                 sweep_seconds: float = 1.5) -> None:
        super().__init__(name=name)
        if min(seconds, recent, plate_radius, sweep, sweep_seconds) < 0:
            raise ValueError(
                f"ConfirmSighting: seconds, recent, plate_radius, sweep and sweep_seconds must be >= 0, got "
                f"{seconds}, {recent}, {plate_radius}, {sweep}, {sweep_seconds}"
            )
        self.seconds = float(seconds)
        self.recent = float(recent)
        self.max_hits = int(max_hits)
        self.plate_radius = float(plate_radius)
        self.sweep = float(sweep)
        self.sweep_seconds = float(sweep_seconds)
        self._t0 = 0.0
        self._head: tuple[float, float] | None = None  # the head's angles before the sweep, while turned

    def initialise(self) -> None:
        """Start the wait."""
        self._t0 = self.now()
        self._head = None

    def update(self) -> Status:
        """SUCCESS on a recent or new detection; FAILURE when ``seconds`` and the sweep pass without one."""
        lm = self.landmark()
        if lm is None:
            return self.fail("no landmark to confirm")
        if lm.hits > self.max_hits:
            self.feedback_message = f"{lm.id} detected {lm.hits} times"
            return Status.SUCCESS
        if lm.last_seen >= self._t0 - self.recent:
            self.feedback_message = f"{lm.id} seen {self.now() - lm.last_seen:.1f} s ago"
            return Status.SUCCESS
        waited = self.now() - self._t0
        plate = self._plate(lm) if waited >= self.seconds else None
        if plate is not None:
            self.feedback_message = f"{lm.id}: its room label {plate.id} seen {self.now() - plate.last_seen:.1f} s ago"
            return Status.SUCCESS
        if waited >= self.seconds and self._head is None and self.sweep > 0 and self.sweep_seconds > 0:
            pan, tilt = self.robot.pan_tilt()
            towards, _ = pan_tilt_towards(self.robot.pose(), lm.position, 0.0)
            self._head = (pan, tilt)
            self.robot.set_pan_tilt(pan + math.copysign(self.sweep, wrap_angle(towards - pan)), tilt)
            self.feedback_message = f"{lm.id} not seen: head turned {math.degrees(self.sweep):.0f} deg towards it"
            # A retry of the check: counted in the episode's recoveries (result.json, console, tables).
            self.log.write("retry", subtree=f"{self.name} (head turn)", failed=self.name, recovery="head turn",
                           landmark=lm.id, attempt=2, retries=1)
        limit = self.seconds + (self.sweep_seconds if self._head is not None else 0.0)
        if waited >= limit:
            turned = f", head turned {math.degrees(self.sweep):.0f} deg towards it" if self._head is not None else ""
            return self.fail(f"{lm.id} (nor a room label beside it) not detected again from close by in "
                             f"{limit:g} s{turned}: taken for a false detection", landmark=lm.id)
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        """Turn the head back where it was before the sweep."""
        if self._head is not None and self.robot is not None:
            self.robot.set_pan_tilt(*self._head)
        self._head = None

    def _plate(self, lm: Landmark) -> Landmark | None:
        """A room label within ``plate_radius`` of door ``lm`` seen since the check began (or lately)."""
        if lm.category != DOOR or self.plate_radius <= 0 or self.bank is None:
            return None
        for plate in self.bank.objects(ROOM_LABEL):
            if plate.last_seen >= self._t0 - self.recent and math.dist(plate.xy, lm.xy) <= self.plate_radius:
                return plate
        return None
