"""Speak: say a sentence (fixed, or from the blackboard) and wait until it has been said."""

from __future__ import annotations

from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.base import RobotBehaviour


class Speak(RobotBehaviour):
    """Say ``text`` (or the blackboard value under ``text_key``); SUCCESS when speech ends.

    The sentence starts the ``conversation`` transcript (``"Robot: ..."``) that Listen extends.

    Args:
        name: node name.
        text: a fixed sentence; ``{floor}``-style fields are filled from the blackboard.
        text_key: blackboard key holding the sentence (used when ``text`` is None).
    """

    WRITES = (keys.CONVERSATION,)
    READS = (keys.QUESTION, keys.TARGET_FLOOR, keys.GOAL, keys.GOAL_ROOM)

    def __init__(self, name: str = "Speak", text: str | None = None, text_key: str | None = keys.QUESTION) -> None:
        if text_key and text_key not in self.READS:
            self.READS = (*self.READS, text_key)
        super().__init__(name=name)
        self.text = text
        self.text_key = text_key
        self.said = ""

    def sentence(self) -> str | None:
        """The sentence to say."""
        if self.text is not None:
            fields = {k: self.read(k) for k in (keys.TARGET_FLOOR, keys.GOAL, keys.GOAL_ROOM)}
            return self.text.format(
                floor=fields[keys.TARGET_FLOOR], goal=fields[keys.GOAL], room=fields[keys.GOAL_ROOM]
            )
        return self.read(self.text_key) if self.text_key else None

    def initialise(self) -> None:
        """Start speaking."""
        self.said = self.sentence() or ""
        if self.said:
            self.robot.say(self.said)
            self.bb.set(keys.CONVERSATION, f"Robot: {self.said}")
            self.log.write("dialogue", speaker="robot", text=self.said)

    def update(self) -> Status:
        """RUNNING while speaking."""
        if not self.said:
            return self.fail("nothing to say")
        return Status.RUNNING if self.robot.speaking() else Status.SUCCESS
