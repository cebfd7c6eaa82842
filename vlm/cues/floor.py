"""Floor cue: a goal on another floor is reached by the elevator, so find one.

The goal's label says its floor (:attr:`reasonnav.labels.RoomLabel.floor`), or a person did. On
another floor the doors here cannot be the goal; what helps is an elevator, a sign row that points
to one ("Elevator", "Lifts"), or unexplored space where one may be.
"""

from __future__ import annotations

import math

from reasonnav.perception.landmarks import CARDINALS, DOOR, ELEVATOR, SIGN, Landmark, cardinal_to_yaw
from reasonnav.vlm.cues import Cue, CueContext, Evidence, Heading, cone_field, register_cue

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


@register_cue
class FloorCue(Cue):
    """Goal on another floor: kind ``floor`` (the elevators seen) and ``elevator_sign`` (a row to one)."""

    name = "floor"
    default_trust = 1.0

    def observe(self, ctx: CueContext) -> list[Evidence]:
        """Nothing when the goal's floor is unknown or this one."""
        if ctx.goal is None or ctx.target_floor is None or ctx.target_floor == ctx.floor:
            return []
        elevators = [i for i in ctx.candidates if ctx.lms[i].category == ELEVATOR]
        # A snapshot's floor 0 is its default (the robot's floor was not given): no ruling out.
        doors = {i for i in ctx.candidates if ctx.lms[i].category == DOOR} if ctx.floor != 0 else set()
        out = [
            self.evidence(
                "floor",
                f"I am looking for {ctx.name} on floor {ctx.target_floor} but I am on floor {ctx.floor}",
                ruled_out=doors,
                informative={i: 1.0 for i in elevators},
                data={"target_floor": ctx.target_floor, "elevators": elevators},
            )
        ]
        hit = elevator_sign(ctx.lms)
        if hit is not None:
            sign_i, cardinal = hit
            yaw = cardinal_to_yaw(cardinal)
            out.append(
                self.evidence(
                    "elevator_sign",
                    f"sign {sign_i} points to the elevator to the {cardinal}",
                    field=cone_field(ctx.lms[sign_i].xy, yaw, math.radians(45.0)),
                    heading=Heading(ctx.lms[sign_i].xy, yaw, "elevator", None, f"sign {sign_i}"),
                    landmark=sign_i,
                    data={"cardinal": cardinal},
                )
            )
        return out
