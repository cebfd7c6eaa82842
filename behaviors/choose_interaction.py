"""ChooseInteraction: which question to ask the person in front (paper appendix, prompt 4)."""

from __future__ import annotations

from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.backend_call import PendingCall
from reasonnav.behaviors.base import RobotBehaviour
from reasonnav.vlm.base import BackendError

#: The paper's exact question texts (appendix, Human Interaction Details).
QUESTIONS: dict[int, str] = {
    1: "Hi, I am a delivery robot! How can I help you?",
    2: "Hi, I am a delivery robot! Do you know where {goal} is?",
    3: "Hi, I am a delivery robot! Do you know which room # {goal} is in?",
}


def question_text(kind: int, goal: str | None) -> str:
    """The question for interaction ``kind`` (1, 2 or 3) about ``goal``."""
    if kind not in QUESTIONS:
        raise ValueError(f"interaction type must be 1, 2 or 3, got {kind!r}")
    return QUESTIONS[kind].format(goal=goal)


def learned_info(bank: object) -> str:
    """What the robot has learned so far, as prompt 4's ``learned_info`` (people's notes)."""
    notes = [lm.info["note"] for lm in bank.objects("person") if lm.info.get("note")]  # type: ignore[attr-defined]
    return "; ".join(notes) if notes else "None"


class ChooseInteraction(RobotBehaviour):
    """Ask the backend which interaction fits; write ``interaction`` and the ``question`` text.

    Directions are asked about the room ("Room 3027"); directory questions about the staff name.
    An answer outside 1-3, or a backend error, falls back to 3 while only a name is known and to 2
    otherwise (1 only when there is no goal yet). Recorded as a recovery.

    Args:
        name: node name.
    """

    READS = (keys.GOAL, keys.GOAL_ROOM)
    WRITES = (keys.INTERACTION, keys.QUESTION)
    NEEDS = ("robot", "backend")

    def __init__(self, name: str = "ChooseInteraction") -> None:
        super().__init__(name=name)
        self._call: PendingCall | None = None

    def _default(self) -> int:
        goal, room = self.read(keys.GOAL), self.read(keys.GOAL_ROOM)
        if goal is None and room is None:
            return 1
        return 2 if room else 3

    def _goal_words(self, kind: int) -> str | None:
        goal, room = self.read(keys.GOAL), self.read(keys.GOAL_ROOM)
        if kind == 3:
            return goal if goal and goal != room else (f"Room {room}" if room else goal)
        return keys.target_text(goal, room)

    def initialise(self) -> None:
        """Start the backend call."""
        goal = self.read(keys.GOAL)
        goal_text = None if goal is None and self.read(keys.GOAL_ROOM) is None else self._goal_words(2)
        info = learned_info(self.bank) if self.bank is not None else "None"
        self._call = PendingCall(
            self.backend.choose_interaction, (goal_text, info), self.now(), self.config.decision_latency, self.calls
        )

    def update(self) -> Status:
        """Poll; write the interaction and question."""
        if self._call is None or not self._call.ready(self.now()):
            return Status.RUNNING
        call, self._call = self._call, None
        try:
            choice = call.result()
            kind = int(choice.kind)
            self.log.write("backend_call", leaf=self.name, record=choice.record)
        except (BackendError, TypeError, ValueError) as exc:
            kind = -1
            self.log.write("error", leaf=self.name, error=str(exc))
        if kind not in QUESTIONS or (kind == 1 and self._default() != 1):
            fixed = self._default()
            self.log.write("recovery", leaf=self.name, problem=f"interaction {kind} not usable", used=fixed)
            kind = fixed
        self.bb.set(keys.INTERACTION, kind)
        self.bb.set(keys.QUESTION, question_text(kind, self._goal_words(kind)))
        self.feedback_message = f"interaction {kind}"
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        """Interrupted: stop waiting."""
        if new_status == Status.INVALID and self._call is not None:
            self._call.abandon()
        self._call = None
