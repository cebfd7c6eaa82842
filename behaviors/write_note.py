"""WriteNote: turn a conversation into a note in cardinal directions (paper appendix, prompt 5)."""

from __future__ import annotations

from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.backend_call import PendingCall
from reasonnav.behaviors.base import RobotBehaviour
from reasonnav.behaviors.maps import facing_map
from reasonnav.perception.landmarks import yaw_to_cardinal
from reasonnav.vlm.base import BackendError

NO_ANSWER_NOTE = "No information gained: the person did not answer."
NO_INFO_NOTE = "No information gained from this person."


class WriteNote(RobotBehaviour):
    """Write a note for later from the last exchange and attach it to the person (``landmark``).

    The robot's facing while listening is ``yaw_to_cardinal(pose.yaw)``; the map image is rotated
    so that up is that facing (prompt 5 says "the image is already aligned with relative
    directions"). No answer -> the note says no information was gained (no backend call).

    Args:
        name: node name.
    """

    READS = (keys.LANDMARK, keys.HEARD, keys.CONVERSATION, keys.GOAL, keys.GOAL_ROOM)
    NEEDS = ("robot", "bank", "backend")

    def __init__(self, name: str = "WriteNote") -> None:
        super().__init__(name=name)
        self._call: PendingCall | None = None
        self.note = ""

    def initialise(self) -> None:
        """Start the note call (unless there was no answer)."""
        self._call = None
        self.note = ""
        heard = self.read(keys.HEARD, "") or ""
        if not heard:
            self.note = NO_ANSWER_NOTE
            return
        pose = self.robot.pose()
        facing = yaw_to_cardinal(pose.yaw)
        image = facing_map(self.robot, self.bank, pose) if self.config.use_map_image else None
        target = keys.target_text(self.read(keys.GOAL), self.read(keys.GOAL_ROOM))
        convo = self.read(keys.CONVERSATION, "") or f"Person: {heard}"
        self._call = PendingCall(
            self.backend.write_note, (target, facing, image, convo), self.now(), self.config.decision_latency,
            self.calls,
        )

    def update(self) -> Status:
        """Poll; attach the note."""
        if self._call is not None:
            if not self._call.ready(self.now()):
                return Status.RUNNING
            call, self._call = self._call, None
            try:
                note = call.result()
                self.log.write("backend_call", leaf=self.name, record=note.record)
                self.note = note.text.strip() or NO_INFO_NOTE
            except BackendError as exc:
                return self.fail(f"write_note failed: {exc}")
        person = self.read(keys.LANDMARK)
        try:
            self.bank.attach(person, note=self.note)
        except KeyError:
            return self.fail(f"person {person!r} is no longer in the memory bank")
        self.log.write("attach", landmark=person, note=self.note)
        self.feedback_message = self.note
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        """Interrupted: stop waiting."""
        if new_status == Status.INVALID and self._call is not None:
            self._call.abandon()
        self._call = None
