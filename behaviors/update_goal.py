"""UpdateGoal: take a goal from a person's answer (task at start-up, or a directory answer)."""

from __future__ import annotations

import re

from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.base import RobotBehaviour
from reasonnav.labels import parse_label

_ROOM_RE = re.compile(r"\b(?:room|rm\.?|#|number)\s*#?\s*([A-Z]?\d{2,5}[A-Z]?)\b", re.IGNORECASE)
_NUM_RE = re.compile(r"\b([A-Z]?\d{3,5}[A-Z]?)\b")


def parse_room(text: str) -> str | None:
    """A room number in an answer (``"It's room 3027"`` -> ``"3027"``), or None.

    Uses :func:`reasonnav.vlm.dialogue.parse_directory_answer` when available.
    """
    try:
        from reasonnav.vlm.dialogue import parse_directory_answer
    except ImportError:  # the dialogue module is optional for this leaf
        parse_directory_answer = None
    if parse_directory_answer is not None:
        found = parse_directory_answer(text)
        if found:
            return str(found)
    m = _ROOM_RE.search(text) or _NUM_RE.search(text)
    if m:
        return m.group(1).upper()
    # Other label formats ("room B-219", "1-101", "3.027"): the one label parser.
    label = parse_label(text)
    return str(label) if label is not None else None


class UpdateGoal(RobotBehaviour):
    """Parse ``heard`` for a room number; write ``goal_room`` (and ``goal`` when none was set).

    Used after a directory question (interaction 3: the goal becomes the room) and at start-up
    (interaction 1: the task). Attaches what was learned to the person as a note. FAILURE when the
    answer names no room (recorded as no information).

    Args:
        name: node name.
        floor_of_room: maps a room number to its floor (None: leading digit for 3+ digit numbers).
    """

    READS = (keys.HEARD, keys.LANDMARK)
    WRITES = (keys.GOAL, keys.GOAL_ROOM, keys.TARGET_FLOOR)
    NEEDS = ("robot",)

    def __init__(self, name: str = "UpdateGoal") -> None:
        super().__init__(name=name)

    def update(self) -> Status:
        """Parse and write the goal."""
        heard = self.read(keys.HEARD, "") or ""
        room = parse_room(heard) if heard else None
        person = self.read(keys.LANDMARK)
        if room is None:
            if self.bank is not None and person is not None:
                try:
                    self.bank.attach(person, note="No information gained from this person.")
                except KeyError:
                    pass
            return self.fail("no room number in the answer", heard=heard)
        old_goal = self.read(keys.GOAL)
        if old_goal is None:
            self.bb.set(keys.GOAL, room)
        self.bb.set(keys.GOAL_ROOM, room)
        self.bb.set(keys.TARGET_FLOOR, floor_of_room(room))
        self.log.write("goal_update", goal=old_goal or room, goal_room=room, heard=heard)
        if self.bank is not None and person is not None:
            try:
                self.bank.attach(person, note=f"{old_goal or 'The goal'} is in room {room}.")
            except KeyError:
                pass
        self.feedback_message = f"goal room {room}"
        return Status.SUCCESS


def floor_of_room(room: str | None) -> int | None:
    """The floor a room number suggests: its leading digit(s) before the last two digits.

    ``"3027"`` -> 3 (hospital numbering 3001-3041 on floor 3), ``"103"`` -> 1, ``"B214"`` -> 2.
    """
    if not room:
        return None
    label = parse_label(room)
    if label is not None and (label.block or label.prefix):
        return label.floor
    digits = re.sub(r"\D", "", room)
    if len(digits) < 3:
        return None
    return int(digits[0]) if len(digits) == 4 else int(digits[:-2])
