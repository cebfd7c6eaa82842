"""Floor cue: a goal on another floor is reached by the elevator, so find one.

The goal's label says its floor (:attr:`reasonnav.labels.RoomLabel.floor`). On another floor the
doors here cannot be the goal; what helps is an elevator, a sign row that points to one
("Elevator", "Lifts"), or unexplored space where one may be.
"""

from __future__ import annotations

from reasonnav.perception.landmarks import CARDINALS, SIGN, Landmark

ELEVATOR_WORDS = ("elevator", "elevators", "lift", "lifts")


def elevator_sign(lms: list[Landmark]) -> tuple[int, str] | None:
    """(sign index, cardinal) of the most recently seen read sign with a row naming an elevator."""
    found: tuple[int, str] | None = None
    for i, lm in enumerate(lms):
        if lm.category != SIGN or not lm.visited:
            continue
        directions = lm.info.get("directions") or {}
        for cardinal in CARDINALS:
            rows = directions.get(cardinal, []) or []
            if any(any(w in str(t).lower().split() for w in ELEVATOR_WORDS) for t in rows):
                if found is None or lm.last_seen >= lms[found[0]].last_seen:
                    found = (i, cardinal)
    return found
