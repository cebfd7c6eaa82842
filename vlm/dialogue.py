"""Dialogue for the offline backend: prompt 4 (which question) and prompt 5 (note in cardinals).

:func:`write_note` turns a person's spoken directions, given relative to the robot ("turn left,
walk about 20 metres, it's the second door on your right"), into a note in map cardinals using
the direction the robot faced while listening, so the note stays valid after the robot moves:
``"Note: Go West about 20 m; the room is the second door on the North side."``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from reasonnav.labels import parse_label
from reasonnav.perception.landmarks import CARDINALS, cardinal_to_yaw, yaw_to_cardinal

NO_INFO_NOTE = "Note: no information gained."

_ORDINALS: dict[str, int] = {
    "first": 1,
    "1st": 1,
    "second": 2,
    "2nd": 2,
    "third": 3,
    "3rd": 3,
    "fourth": 4,
    "4th": 4,
    "fifth": 5,
    "5th": 5,
    "sixth": 6,
    "6th": 6,
    "last": -1,
    "next": 1,
}
_NUMBER_WORDS: dict[str, int] = {
    "one": 1,
    "two": 2,
    "three": 3,
    "four": 4,
    "five": 5,
    "six": 6,
    "seven": 7,
    "eight": 8,
    "nine": 9,
    "ten": 10,
    "fifteen": 15,
    "twenty": 20,
    "thirty": 30,
    "forty": 40,
    "fifty": 50,
    "a few": 5,
    "a couple of": 2,
}
_FLOOR_WORDS: dict[str, int] = {
    "ground": 1,
    "first": 1,
    "second": 2,
    "third": 3,
    "fourth": 4,
    "fifth": 5,
    "sixth": 6,
    "seventh": 7,
    "eighth": 8,
    "ninth": 9,
}

_ROOM_RE = re.compile(
    r"\b(?:room|office|rm\.?|number|#)\s*(?:number\s*|no\.?\s*|#\s*)?([A-Za-z]?\d{2,5}[A-Za-z]?)\b", re.I
)
_BARE_ROOM_RE = re.compile(r"(?<![\w.])([A-Za-z]?\d{3,5}[A-Za-z]?)(?![\w.])")
_DONT_KNOW_RE = re.compile(
    r"\b(don'?t know|do not know|no idea|not sure|can'?t help|cannot help|never heard|not from here|sorry)\b", re.I
)
_DIST_RE = re.compile(
    r"\b(\d+(?:\.\d+)?|" + "|".join(sorted(map(re.escape, _NUMBER_WORDS), key=len, reverse=True)) + r")\s*"
    r"(?:m\b|meters?\b|metres?\b|steps?\b|yards?\b|feet\b|ft\b)",
    re.I,
)
_FLOOR_RE = re.compile(
    r"\b(?:(\d+)(?:st|nd|rd|th)?|(" + "|".join(_FLOOR_WORDS) + r"))\s+(?:floor|level|storey|story)\b"
    r"|\b(?:floor|level)\s+(\d+)\b",
    re.I,
)
_MOVE_RE = re.compile(r"\b(turn|take a|go|walk|head|keep|continue|double|follow|cross|pass)\b")
_STATEMENT_RE = re.compile(r"\b(it'?s|it is|it will be|you'?ll see|is|are)\b")
_BACK_WORDS = ("around", "back", "behind")
_ORDINAL_NAMES = {-1: "last", 1: "first", 2: "second", 3: "third", 4: "fourth", 5: "fifth", 6: "sixth"}
_WAY_RE = re.compile(r"\b(behind|ahead|straight|to your left|to your right)\b")
_ABS_CARD_RE = re.compile(r"\b(north|south|east|west)(?:[- ]?(east|west))?\b", re.I)


# ----------------------------------------------------------------------------------------------
# Prompt 4
# ----------------------------------------------------------------------------------------------


def has_room_number(text: str | None) -> bool:
    """Whether a goal / info text holds a room number (``"Room 3027"``, ``"B214"``)."""
    if not text:
        return False
    return bool(re.search(r"(?<![A-Za-z0-9])[A-Za-z]?\d{2,5}[A-Za-z]?(?![0-9])", str(text)))


def choose_interaction(goal: str | None, learned_info: str) -> int:
    """Which question to ask (prompt 4).

    Returns:
        1 ("How can I help you?") when there is no goal; 3 ("which room # is ... in?") when the goal
        names a person or place rather than a room number and no room number was learned; else 2
        ("Do you know where ... is?").
    """
    if goal is None or not str(goal).strip() or str(goal).strip().lower() == "none":
        return 1
    if not has_room_number(goal) and not has_room_number(learned_info):
        return 3
    return 2


def parse_directory_answer(text: str) -> str | None:
    """The room number in a directory answer ("Dr. Lee's office is room 3027" -> ``"3027"``).

    Returns:
        The room number (letter prefix upper-cased), or None when the answer holds none or says
        the person does not know.
    """
    if not text:
        return None
    person = _person_lines(text) or str(text)
    # Formats with a separator ("B-219", "1-101", "3.027") would be cut short by the regexes below.
    label = parse_label(person)
    if label is not None and label.sep:
        return str(label)
    m = _ROOM_RE.search(person)
    if m is None:
        m = _BARE_ROOM_RE.search(person)
    if m is None:
        return None
    token = m.group(1)
    return token[0].upper() + token[1:] if token[0].isalpha() else token


# ----------------------------------------------------------------------------------------------
# Prompt 5
# ----------------------------------------------------------------------------------------------


def _person_lines(conversation: str) -> str:
    """The person's words in a ``Robot: ... / Person: ...`` transcript (all of it if unlabelled)."""
    lines = str(conversation).splitlines()
    said = []
    labelled = False
    for ln in lines:
        head, sep, rest = ln.partition(":")
        if sep and head.strip().lower() in ("robot", "agent", "assistant"):
            labelled = True
            continue
        if sep and head.strip().lower() in ("person", "human", "user", "npc") or (sep and len(head.split()) <= 3):
            labelled = True
            said.append(rest.strip())
        elif not labelled:
            said.append(ln.strip())
        elif said:
            said[-1] += " " + ln.strip()
    return " ".join(s for s in said if s)


@dataclass
class _Leg:
    cardinal: str
    distance: float | None


def _distance(clause: str) -> float | None:
    m = _DIST_RE.search(clause)
    if not m:
        return None
    raw = m.group(1).lower()
    value = float(raw) if raw[0].isdigit() else float(_NUMBER_WORDS[raw])
    unit = clause[m.end(1) : m.end()].strip().lower()
    if unit.startswith("step"):
        value *= 0.75
    elif unit.startswith(("feet", "ft")):
        value *= 0.3048
    elif unit.startswith("yard"):
        value *= 0.9144
    return value


def _relative_turn(word: str) -> float | None:
    """Heading change (radians, CCW) for a relative direction word."""
    w = word.lower()
    if w in ("left",):
        return math.pi / 2
    if w in ("right",):
        return -math.pi / 2
    if w in ("straight", "ahead", "forward", "forwards", "keep going", "down the hall", "down the corridor"):
        return 0.0
    if w in ("behind", "back", "backwards", "around", "the other way", "opposite"):
        return math.pi
    return None


_REL_RE = re.compile(
    r"\b(left|right|straight|ahead|forwards?|behind|back(?:wards)?|turn around|the other way|opposite|"
    r"keep going|down the (?:hall|corridor))\b",
    re.I,
)


def _side_name(heading: float, side: str) -> str:
    """Cardinal of the left / right side when walking along ``heading`` (radians)."""
    yaw = heading + (math.pi / 2 if side == "left" else -math.pi / 2)
    return yaw_to_cardinal(yaw)


def _facing_yaw(robot_facing: str) -> float:
    name = str(robot_facing).strip()
    for c in CARDINALS:
        if c.lower() == name.lower() or c.lower().replace("-", "") == name.lower().replace("-", "").replace(" ", ""):
            return cardinal_to_yaw(c)
    short = {
        "n": "North",
        "ne": "North-East",
        "e": "East",
        "se": "South-East",
        "s": "South",
        "sw": "South-West",
        "w": "West",
        "nw": "North-West",
    }
    if name.lower() in short:
        return cardinal_to_yaw(short[name.lower()])
    raise ValueError(f"robot_facing must be one of {', '.join(CARDINALS)}; got {robot_facing!r}")


def compose_note(goal: str, robot_facing: str, answer: str) -> str:
    """Turn a person's answer into a note in cardinal directions.

    Args:
        goal: the target, e.g. ``"Room 3027"`` (used only when the answer names no room).
        robot_facing: cardinal the robot faced while listening (``"North"`` ... ``"North-West"``).
        answer: the person's words.

    Returns:
        ``"Note: ..."``; :data:`NO_INFO_NOTE` when the answer gives no usable information.
    """
    heading = _facing_yaw(robot_facing)
    text = " ".join(str(answer).split())
    # "right here" / "right in front of you" / "right away" are not the direction "right".
    text = re.sub(r"\bright (?=here\b|there\b|in front\b|away\b|next\b|by\b|at\b)", "", text, flags=re.I)
    if not text:
        return NO_INFO_NOTE
    legs: list[_Leg] = []
    extras: list[str] = []
    # Clauses: split on sentence ends, commas, semicolons, "then" and "and".
    clauses = [c.strip() for c in re.split(r"[.;,!?]|\bthen\b|\band\b|\bafter that\b", text, flags=re.I) if c.strip()]
    side_note: str | None = None
    last_word = ""
    for clause in clauses:
        low = clause.lower()
        ordinal = None
        for word, n in _ORDINALS.items():
            if re.search(rf"\b{re.escape(word)}\b", low) and re.search(r"\b(door|room|office|one)\b", low):
                ordinal = n
                break
        rel = [w.lower() for w in _REL_RE.findall(clause)]
        abs_card = _ABS_CARD_RE.search(clause)
        moving = bool(_MOVE_RE.search(low))
        statement = bool(_STATEMENT_RE.search(low))
        if ordinal is not None:
            # "the second door on your right" / "the last door on the left"
            side = "left" if re.search(r"\bleft\b", low) else "right" if re.search(r"\bright\b", low) else None
            where = f" on the {_side_name(heading, side)} side" if side else ""
            which = _ORDINAL_NAMES.get(ordinal, f"#{ordinal}")
            side_note = f"the room is the {which} door{where}"
            # "the second door down the hallway behind you": the hallway's direction is the leg.
            m_way = _WAY_RE.search(low)
            if m_way and not legs:
                heading = _facing_yaw(robot_facing) + (_relative_turn(m_way.group(1).split()[-1]) or 0.0)
                legs.append(_Leg(yaw_to_cardinal(heading), _distance(clause)))
            continue
        if abs_card:
            a = abs_card.group(1).capitalize()
            b = abs_card.group(2)
            name = f"{a}-{b.capitalize()}" if b else a
            legs.append(_Leg(name, _distance(clause)))
            heading = cardinal_to_yaw(name)
            continue
        if re.search(r"\b(here|almost there)\b", low) and not moving:
            side_note = "the room is right here"
        m_side = re.search(r"\bon (?:your|the) (left|right)\b", low)
        if m_side and not moving and side_note is not None and side_note.startswith("the room is the ") \
                and " side" not in side_note:
            # "..., on the left" after "it's the second door down the hallway": that door's side.
            side_note += f" on the {_side_name(heading, m_side.group(1))} side"
            continue
        if m_side and not moving:
            if side_note == "the room is right here" or (not legs and side_note is None):
                side_note = f"the room is right here, on the {_side_name(heading, m_side.group(1))} side"
                continue
            # "it's on your left", "you'll see it on your right": where the door is, not a leg.
            side_note = f"the room is on the {_side_name(heading, m_side.group(1))} side"
            continue
        if rel and statement and not moving and legs:
            if rel[0] in ("straight", "ahead", "forward", "forwards") or "front" in low:
                side_note = f"the room is straight ahead, at the {yaw_to_cardinal(heading)} end"
            continue  # "it's straight ahead of you" / "behind you" repeated: no new leg
        if rel and (moving or statement or not legs):
            word = rel[0]
            if word.startswith("turn around"):
                word = "around"
            elif word.startswith(("down the", "keep going")):
                word = "straight"
            word = {"forwards": "forward", "backwards": "back"}.get(word, word)
            if word in _BACK_WORDS and last_word in _BACK_WORDS and legs and legs[-1].distance is None:
                legs[-1].distance = _distance(clause)  # "turn around and go back 20 metres": one leg
                last_word = word
                continue
            turn = _relative_turn(word)
            if turn is not None:
                if not legs:
                    heading = _facing_yaw(robot_facing) + turn
                elif moving:
                    heading = heading + turn
                else:
                    continue
                leg = _Leg(yaw_to_cardinal(heading), _distance(clause))
                if legs and legs[-1].cardinal == leg.cardinal:
                    legs[-1].distance = legs[-1].distance if leg.distance is None else leg.distance
                else:
                    legs.append(leg)
                last_word = word
                continue
        d = _distance(clause)
        if d is not None and legs and legs[-1].distance is None:
            legs[-1].distance = d  # "walk about 20 metres" after "turn left"
            continue
        if d is not None and moving:
            legs.append(_Leg(yaw_to_cardinal(heading), d))
            continue
        fm = _FLOOR_RE.search(clause)
        if fm:
            n = fm.group(1) or fm.group(3)
            floor = int(n) if n else _FLOOR_WORDS[fm.group(2).lower()]
            extras.append(f"it is on floor {floor}")
            extras.append("take the elevator")
            continue
        if re.search(r"\b(elevator|lift)\b", low):
            extras.append("take the elevator")
            continue
        room = _ROOM_RE.search(clause)
        if room:
            extras.append(f"it is room {room.group(1)}")
            continue
    if not legs and side_note is None and not extras:
        return NO_INFO_NOTE
    parts = []
    if legs:
        route = []
        for i, leg in enumerate(legs):
            step = ("Go " if i == 0 else "then ") + leg.cardinal
            if leg.distance is not None:
                step += f" about {leg.distance:.0f} m"
            route.append(step)
        parts.append(", ".join(route))
    if side_note:
        parts.append(side_note)
    parts.extend(dict.fromkeys(extras))  # drop repeats, keep order
    body = "; ".join(parts)
    return f"Note: {body[0].upper()}{body[1:]}."


def write_note(goal: str, robot_facing: str, conversation: str) -> str:
    """Prompt 5 offline: the note for a ``Robot: ... / Person: ...`` transcript.

    Returns:
        ``"Note: ..."`` in cardinal directions, or :data:`NO_INFO_NOTE`.
    """
    said = _person_lines(conversation)
    if not said.strip():
        return NO_INFO_NOTE
    if _DONT_KNOW_RE.search(said) and not (_REL_RE.search(said) or _ABS_CARD_RE.search(said)):
        return NO_INFO_NOTE
    return compose_note(goal, robot_facing, said)
