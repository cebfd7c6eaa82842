"""ReadLabel: read a room label from a full-resolution frame with the backend (paper prompt 2)."""

from __future__ import annotations

from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.backend_call import PendingCall
from reasonnav.behaviors.base import RobotBehaviour
from reasonnav.behaviors.geometry import crop_around
from reasonnav.labels import same_label
from reasonnav.vlm.base import BackendError


def normalise_label(value: object) -> str:
    """Room-number text as compared with the goal: stripped, upper case, no "ROOM" prefix."""
    text = str(value).strip().upper()
    for prefix in ("ROOM ", "ROOM", "RM ", "NO. ", "#"):
        if text.startswith(prefix):
            text = text[len(prefix) :].strip()
    return text


class ReadLabel(RobotBehaviour):
    """Crop the label from a full-resolution frame, read it, attach it to the door, check the goal.

    The crop is centred on the label's projected 3D position and sized from its metric size; when
    the crop reads -1 (no sign seen), the whole frame is read once more. The text is attached to
    the door (``landmark``) as ``label``; ``goal_reached`` is written True when it matches
    ``goal_room``. -1 / -2 readings attach nothing and return FAILURE.

    Args:
        name: node name.
        label_key: blackboard key of the room-label landmark.
        min_confidence: readings below this confidence count as unreadable.
    """

    READS = (keys.LANDMARK, keys.LABEL_ID, keys.GOAL_ROOM)
    WRITES = (keys.GOAL_REACHED,)
    NEEDS = ("robot", "bank", "backend")

    def __init__(self, name: str = "ReadLabel", label_key: str = keys.LABEL_ID, min_confidence: float = 0.3) -> None:
        super().__init__(name=name)
        self.label_key = label_key
        self.min_confidence = min_confidence
        self._call: PendingCall | None = None
        self._whole_frame_tried = False
        self._frame = None

    def _start(self, image: object) -> None:
        self._call = PendingCall(
            self.backend.read_label, (image,), self.now(), self.config.decision_latency, self.calls
        )

    def initialise(self) -> None:
        """Grab a full-resolution frame and start reading the crop."""
        self._call = None
        self._whole_frame_tried = False
        self._frame = self.robot.camera_frame(full_resolution=True)
        if self._frame is None:
            return
        label = self.landmark(self.label_key)
        crop = None
        if label is not None:
            size = label.size if label.size[0] > 0 else (0.3, 0.15)
            crop = crop_around(self._frame, label.position, size)
        if crop is None:
            self._whole_frame_tried = True
            crop = self._frame.rgb
        self._start(crop)

    def update(self) -> Status:
        """Poll the reading; attach and compare when it arrives."""
        if self._frame is None:
            return self.fail("no camera frame")
        if self._call is None or not self._call.ready(self.now()):
            return Status.RUNNING
        call, self._call = self._call, None
        try:
            reading = call.result()
        except BackendError as exc:
            return self.fail(f"read_label failed: {exc}")
        self.log.write("backend_call", leaf=self.name, record=reading.record)
        value = reading.value
        if str(value) in ("-1", "-2") or reading.confidence < self.min_confidence:
            if str(value) == "-1" and not self._whole_frame_tried:
                self._whole_frame_tried = True
                self._start(self._frame.rgb)
                return Status.RUNNING
            return self.fail(f"label unreadable ({value}; confidence {reading.confidence:.2f})", value=value)
        text = normalise_label(value)
        door = self.landmark()
        if door is not None and self.bank is not None:
            self.bank.attach(door.id, label=text, label_confidence=float(reading.confidence))
            self.log.write("attach", landmark=door.id, label=text, confidence=reading.confidence)
        goal_room = self.read(keys.GOAL_ROOM)
        # One parser for every label format: "B-219" on the plate is the goal "b219".
        reached = goal_room is not None and (text == normalise_label(goal_room) or same_label(text, str(goal_room)))
        if reached:
            self.bb.set(keys.GOAL_REACHED, True)
        self.feedback_message = f"read {text!r}" + (" (goal!)" if reached else "")
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        """Interrupted: stop waiting for the reading. Either way, let go of the full-resolution frame."""
        if new_status == Status.INVALID and self._call is not None:
            self._call.abandon()
        self._call = None
        self._frame = None
