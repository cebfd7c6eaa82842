"""Department cue: signs that name departments ("Radiology ->"), linked to the goal by the directory.

Some buildings sign departments, not room numbers. The staff directory (or a person) says which
department the goal room is in ("Dr. Kim is in room 214, department Radiology."); a read sign row
naming that department then gives the direction, as a range row would. When a row lists the goal
itself, the sign cue gives the way and this cue says nothing.
"""

from __future__ import annotations

import re

from reasonnav.labels import RoomLabel, same_label
from reasonnav.perception.landmarks import Landmark
from reasonnav.vlm.cues import Cue, CueContext, Evidence, register_cue
from reasonnav.vlm.cues.sign import sign_direction, sign_evidence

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


@register_cue
class DepartmentCue(Cue):
    """The goal's department (from the directory or a person) matched to a sign row."""

    name = "department"
    default_trust = 0.8

    def observe(self, ctx: CueContext) -> list[Evidence]:
        """A ``sign`` evidence for the row naming the goal's department, when no row lists the goal."""
        if ctx.goal is None or sign_direction(ctx.goal, ctx.lms, ctx.robot) is not None:
            return []
        dept = goal_department(ctx.goal, ctx.lms)
        if dept is None:
            return []
        hit = sign_direction(ctx.goal, ctx.lms, ctx.robot, match=lambda t: names_department(t, dept))
        if hit is None:
            return []
        text = f"the directory puts {ctx.name} in {dept}; Sign {hit[0]} lists {hit[2]} to the {hit[1]}"
        ev = sign_evidence(ctx, self, hit, text)
        ev.data["department"] = dept
        return [ev]
