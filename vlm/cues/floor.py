"""Floor cue: a goal on another floor is reached by the elevator, so find one.

The goal's label says its floor (:attr:`reasonnav.labels.RoomLabel.floor`), or a person did. On
another floor the doors here cannot be the goal; what helps is an elevator, a sign row that points
to one ("Elevator", "Lifts"), or unexplored space where one may be.
"""

from __future__ import annotations

import math

from reasonnav.perception.landmarks import CARDINALS, DOOR, ELEVATOR, SIGN, Landmark, cardinal_to_yaw
from reasonnav.types import Pose2D
from reasonnav.vlm.cues import Cue, CueContext, Evidence, Heading, cone_field, register_cue

ELEVATOR_WORDS = ("elevator", "elevators", "lift", "lifts")


def names_elevator(text: str) -> bool:
    """Whether a sign row names an elevator (``Elevator``, ``Lifts ->``; not ``Elevation``)."""
    return any(w in str(text).lower().replace("-", " ").split() for w in ELEVATOR_WORDS)


def elevator_sign(lms: list[Landmark], robot: Pose2D | None = None) -> tuple[int, str] | None:
    """(sign index, cardinal) of the read sign whose elevator row to follow now, or None.

    As with a goal's row (:func:`reasonnav.vlm.cues.sign.sign_direction`): a sign whose elevator
    row points at another such sign (the next junction's, reached by following it) is superseded
    by it, and of those left the nearest to the robot is followed. Without a robot pose, the most
    recently seen sign.
    """
    hits = [
        i for i, lm in enumerate(lms)
        if lm.category == SIGN and lm.visited
        and any(names_elevator(t) for rows in (lm.info.get("directions") or {}).values() for t in rows or [])
    ]
    if not hits:
        return None
    if robot is None:
        i = max(hits, key=lambda j: (lms[j].last_seen, j))
        directions = lms[i].info.get("directions") or {}
        return i, next(c for c in CARDINALS if any(names_elevator(t) for t in directions.get(c, []) or []))
    from reasonnav.vlm.cues.sign import sign_direction

    hit = sign_direction(None, lms, robot, match=names_elevator)  # type: ignore[arg-type]
    return None if hit is None else (hit[0], hit[1])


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
        hit = elevator_sign(ctx.lms, ctx.robot)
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
