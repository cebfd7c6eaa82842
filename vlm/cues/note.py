"""Person's-note cue: a note in cardinal directions ("Go West about 20 m, then North").

A note with distances puts the goal at a spot; a vague note ("Go South") gives a direction. A
note can be a lie, so its trust is below a sign's (the decision lets a sign's direction outrank a
vague note). People not asked yet are informative: asking narrows the belief.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from reasonnav.perception.landmarks import PERSON, Landmark, cardinal_to_yaw
from reasonnav.vlm.cues import Cue, CueContext, Evidence, Heading, cone_field, gaussian_field, register_cue

_CARDINAL_WORDS: dict[str, str] = {
    "north-east": "North-East",
    "northeast": "North-East",
    "north east": "North-East",
    "north-west": "North-West",
    "northwest": "North-West",
    "north west": "North-West",
    "south-east": "South-East",
    "southeast": "South-East",
    "south east": "South-East",
    "south-west": "South-West",
    "southwest": "South-West",
    "south west": "South-West",
    "north": "North",
    "south": "South",
    "east": "East",
    "west": "West",
}
_CARD_RE = re.compile(
    r"\b(" + "|".join(sorted((re.escape(k) for k in _CARDINAL_WORDS), key=len, reverse=True)) + r")(?:ward|wards)?\b",
    re.IGNORECASE,
)
_DIST_RE = re.compile(r"(\d+(?:\.\d+)?)\s*(?:m\b|meters?\b|metres?\b)", re.IGNORECASE)
_SIDE_RE = re.compile(r"\bon the (north|south|east|west)(?:ern)? side\b", re.IGNORECASE)

#: Metres walked for a leg whose distance the note does not say.
DEFAULT_LEG = 5.0


@dataclass
class NoteLeg:
    """One leg of a route in a note: a cardinal direction and, when said, a distance (metres)."""

    cardinal: str
    distance: float | None


def parse_note_legs(note: str) -> list[NoteLeg]:
    """Route legs in a note, e.g. "Go West about 20 m, then North" -> [West 20, North ?].

    Cardinals that only name a side ("the second door on the East side") are not legs.
    """
    if not note:
        return []
    text = _SIDE_RE.sub(" ", str(note))
    legs: list[NoteLeg] = []
    matches = list(_CARD_RE.finditer(text))
    for i, m in enumerate(matches):
        cardinal = _CARDINAL_WORDS[m.group(1).lower().replace("  ", " ")]
        end = matches[i + 1].start() if i + 1 < len(matches) else len(text)
        # A distance belongs to the leg whose cardinal it follows, or precedes within the clause.
        seg_after = text[m.end() : end]
        start_before = matches[i - 1].end() if i > 0 else 0
        seg_before = text[start_before : m.start()]
        d = _DIST_RE.search(seg_after.split(",")[0].split(";")[0].split(" then ")[0])
        if d is None:
            tail = re.split(r"[,;.]|\bthen\b", seg_before)[-1]
            d = _DIST_RE.search(tail)
        legs.append(NoteLeg(cardinal, float(d.group(1)) if d else None))
    return legs


def note_is_informative(note: str) -> bool:
    """False for empty notes and "no information gained" notes."""
    if not note:
        return False
    low = str(note).lower()
    return not ("no information" in low or "no info" in low or "don't know" in low or "do not know" in low)


def note_direction(lms: list[Landmark]) -> tuple[int, list[NoteLeg], str] | None:
    """(person index, route legs, note) for the most recent informative note with a direction."""
    found = None
    for i, lm in enumerate(lms):
        if lm.category != PERSON or not lm.visited:
            continue
        note = lm.info.get("note", "")
        if not note_is_informative(note):
            continue
        legs = parse_note_legs(note)
        if legs:
            if found is None or lm.last_seen >= lms[found[0]].last_seen:
                found = (i, legs, str(note))
    return found


def note_spot(origin: tuple[float, float], legs: list[NoteLeg]) -> tuple[float, float]:
    """Where walking the legs from ``origin`` ends (legs without a distance count DEFAULT_LEG metres)."""
    px, py = origin
    for leg in legs:
        d = leg.distance if leg.distance is not None else DEFAULT_LEG
        yaw = cardinal_to_yaw(leg.cardinal)
        px, py = px + d * math.cos(yaw), py + d * math.sin(yaw)
    return px, py


@register_cue
class NoteCue(Cue):
    """The latest informative note (kind ``note``); people not asked yet (kind ``unasked_person``)."""

    name = "note"
    default_trust = 0.5

    def observe(self, ctx: CueContext) -> list[Evidence]:
        """Evidence from the most recent note with a direction and from the people not asked."""
        out: list[Evidence] = []
        hit = note_direction(ctx.lms)
        if hit is not None:
            person_i, legs, note = hit
            origin = ctx.lms[person_i].xy
            yaw = cardinal_to_yaw(legs[0].cardinal)
            spot = note_spot(origin, legs) if legs[0].distance is not None else None
            out.append(
                self.evidence(
                    "note",
                    f"person {person_i} said: {note!r}",
                    field=gaussian_field(spot, 6.0) if spot is not None else cone_field(origin, yaw, math.radians(60)),
                    heading=Heading(origin, yaw, "note", None, f"the {legs[0].cardinal} from person {person_i}"),
                    spot=spot,
                    landmark=person_i,
                    data={"legs": legs, "note": note},
                )
            )
        people = {i: self.trust for i in ctx.candidates if ctx.lms[i].category == PERSON}
        if people:
            out.append(self.evidence("unasked_person", f"{len(people)} person(s) not asked", informative=people))
        return out
