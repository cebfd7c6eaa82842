"""Department cue: signs that name departments ("Radiology ->"), linked to the goal by the directory.

Some buildings sign departments, not room numbers. The staff directory (or a person) says which
department the goal room is in ("Dr. Kim is in room 214, department Radiology."); a read sign row
naming that department then gives the direction, as a range row would.
"""

from __future__ import annotations

import re

from reasonnav.labels import RoomLabel, same_label
from reasonnav.perception.landmarks import Landmark

_DEPT_RE = re.compile(
    r"\broom\s+(?P<room>[^\s,]+?)[.,]?\s*,?\s*(?:department|dept\.?)\s+(?P<dept>[A-Za-z][A-Za-z &'-]*[A-Za-z])", re.I
)


def goal_department(goal: RoomLabel | None, lms: list[Landmark]) -> str | None:
    """The goal room's department from a note on a visited landmark (directory, person), or None."""
    if goal is None:
        return None
    for lm in lms:
        note = lm.info.get("note") if lm.visited else None
        if not note:
            continue
        for m in _DEPT_RE.finditer(str(note)):
            if same_label(m.group("room"), str(goal)):
                return m.group("dept").strip()
    return None


def names_department(text: str, department: str) -> bool:
    """Whether a sign row names the department (whole words, any case)."""
    words = re.findall(r"[a-z]+", str(text).lower())
    want = re.findall(r"[a-z]+", department.lower())
    n = len(want)
    return n > 0 and any(words[i : i + n] == want for i in range(len(words) - n + 1))
