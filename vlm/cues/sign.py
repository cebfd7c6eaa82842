"""Sign-direction cue: a read sign whose row lists the goal (a range or the number) points the way.

The paper's prompt: "If directions are available in the json, follow those directions. This will
take precedence". Of the visited signs whose rows list the goal, one that points at another such
sign is superseded by it (the robot got there by following it); the nearest remaining sign gives
the direction. Unread signs are informative: reading one narrows the belief, as far as the signs
read so far in this building say a detected "sign" is a real one (:func:`sign_reliability`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from reasonnav.labels import RoomLabel, row_covers, row_span
from reasonnav.perception.landmarks import CARDINALS, SIGN, Landmark, cardinal_to_yaw
from reasonnav.types import Pose2D
from reasonnav.vlm.cues import Cue, CueContext, Evidence, Heading, cone_field, in_cone, register_cue

#: Half-angle (radians) of the cone around a sign row's direction.
SIGN_CONE = math.radians(35.0)
#: Metres off a direction's line that still count as along it (a corridor and its doors).
CORRIDOR_BAND = 3.0


def sign_direction(
    goal: RoomLabel | None,
    lms: list[Landmark],
    robot: Pose2D,
    match: Callable[[str], bool] | None = None,
    corridor_band: float = CORRIDOR_BAND,
    sign_cone: float = SIGN_CONE,
) -> tuple[int, str, str] | None:
    """(sign index, cardinal, row text) for the sign to follow now, or None.

    ``match(row_text)`` says whether a row leads to the goal (default: the row lists it). Of one
    sign's rows listing the goal, the narrowest wins: the row naming the room itself over a range
    holding it (``1085 Stairs`` over ``1085-1100 Support``), then the shorter range; with ``match``,
    the first row in cardinal order.

    Among visited signs whose rows list the goal, one that points at another of them (the next
    junction's sign, which the robot reached by following it) is superseded by it; of the signs
    left, the one nearest the robot is followed. This keeps the robot on the latest sign of a
    chain instead of flipping between two signs as its distance to each changes.
    """
    hits: list[tuple[int, str, str]] = []
    for i, lm in enumerate(lms):
        if lm.category != SIGN or not lm.visited:
            continue
        directions = lm.info.get("directions") or {}
        found = None
        width = math.inf
        for cardinal in CARDINALS:
            for text in directions.get(cardinal, []) or []:
                hit = match(text) if match is not None else row_covers(text, goal)
                if not hit:
                    continue
                # A row naming the room itself outranks a range holding it, and a narrow range a
                # wide one (a misread range end can make two rows cover the goal).
                span = row_span(text, goal) if match is None else None
                w = float(span[1] - span[0]) if span is not None else math.inf
                if found is None or w < width:
                    found, width = (i, cardinal, str(text)), w
        if found is not None:
            hits.append(found)
    if not hits:
        return None

    def superseded(hit: tuple[int, str, str]) -> bool:
        h = Heading(lms[hit[0]].xy, cardinal_to_yaw(hit[1]), "sign", None, "")
        for other, _, _ in hits:
            xy = lms[other].xy
            if other != hit[0] and h.progress(xy) > 1.0 and (
                h.lateral(xy) <= corridor_band or in_cone(h.origin, h.yaw, xy, sign_cone)
            ):
                return True
        return False

    current = [h for h in hits if not superseded(h)] or hits
    return min(current, key=lambda h: (robot.distance_to(lms[h[0]].xy), h[0]))


def sign_record(lms: list[Landmark]) -> tuple[int, int]:
    """(signs read with text, signs read with none) among the visited signs of ``lms``.

    A sign read with no text at all was no directions sign: a poster, a notice board or a picture
    that the detector took for one (the paper's most common false detection). A sign whose skill
    failed before reading (unreachable) has no ``directions`` and counts as neither.
    """
    real = empty = 0
    for lm in lms:
        if lm.category != SIGN or not lm.visited or "directions" not in lm.info:
            continue
        if any(lm.info.get("directions", {}).values()):
            real += 1
        else:
            empty += 1
    return real, empty


def sign_reliability(lms: list[Landmark], record: tuple[int, int] | None = None) -> float:
    """The chance that an unread "sign" here is a real directions sign: ``(real + 1) / (read + 1)``.

    A person who found the last two "signs" to be posters stops walking over to every one. The
    estimate starts at 1 (nothing read: every sign is worth reading), halves after one sign with no
    text, and comes back up with every sign that had text (Laplace's rule of succession, with the
    prior count on the real side so one poster does not outweigh the first real sign).
    ``record`` is :func:`sign_record`'s answer when the caller has it already.
    """
    real, empty = record if record is not None else sign_record(lms)
    return (real + 1.0) / (real + empty + 1.0)


def sign_evidence(ctx: CueContext, cue: Cue, hit: tuple[int, str, str], text: str) -> Evidence:
    """Evidence for following row ``hit`` of a sign: a heading and a cone in the belief."""
    sign_i, cardinal, row = hit
    origin = ctx.lms[sign_i].xy
    yaw = cardinal_to_yaw(cardinal)
    span = row_span(row, ctx.goal) if ctx.goal is not None else None
    heading = Heading(origin, yaw, "sign", span, f"the {cardinal} from sign {sign_i}")
    return cue.evidence(
        "sign",
        text,
        field=cone_field(origin, yaw, SIGN_CONE + math.radians(10.0)),
        heading=heading,
        landmark=sign_i,
        data={"cardinal": cardinal, "row": row},
    )


@register_cue
class SignCue(Cue):
    """A read sign listing the goal gives the way; unread signs are informative."""

    name = "sign"
    default_trust = 0.9

    def observe(self, ctx: CueContext) -> list[Evidence]:
        """The sign row to follow (kind ``sign``) and the unread signs (kind ``unread_sign``)."""
        out: list[Evidence] = []
        if ctx.goal is not None:
            hit = sign_direction(ctx.goal, ctx.lms, ctx.robot)
            if hit is not None:
                out.append(sign_evidence(ctx, self, hit, f"Sign {hit[0]} lists {hit[2]} to the {hit[1]}"))
        p = sign_reliability(ctx.lms)
        unread = {i: self.trust * p for i in ctx.candidates if ctx.lms[i].category == SIGN}
        if unread:
            out.append(self.evidence("unread_sign", f"{len(unread)} unread sign(s)", informative=unread, data={"p": p}))
        return out
