"""Listen: wait for a reply; silence ("") is recorded as no information (the person may have left)."""

from __future__ import annotations

from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.base import RobotBehaviour


class Listen(RobotBehaviour):
    """Listen for at most ``timeout`` robot seconds; write the transcript to ``heard``.

    Always SUCCESS once listening ended: an empty reply is information too (none was gained),
    and the note-writing leaf records it as such.

    Args:
        name: node name.
        timeout: robot seconds (None: config.listen_timeout).
    """

    READS = (keys.CONVERSATION,)
    WRITES = (keys.HEARD, keys.CONVERSATION)

    def __init__(self, name: str = "Listen", timeout: float | None = None) -> None:
        super().__init__(name=name)
        self.timeout = timeout
        self._t0 = 0.0

    def initialise(self) -> None:
        """Start listening."""
        t = self.timeout if self.timeout is not None else float(self.config.listen_timeout)
        self._t0 = self.now()
        self.robot.listen(t)

    def update(self) -> Status:
        """Poll the transcript."""
        text = self.robot.heard()
        if text is None:
            return Status.RUNNING
        text = text.strip()
        self.bb.set(keys.HEARD, text)
        convo = self.read(keys.CONVERSATION, "") or ""
        self.bb.set(keys.CONVERSATION, f"{convo}\nPerson: {text}" if text else f"{convo}\nPerson: (no answer)")
        self.log.write("dialogue", speaker="person", text=text, no_answer=not text)
        self.feedback_message = repr(text) if text else "no answer"
        return Status.SUCCESS
