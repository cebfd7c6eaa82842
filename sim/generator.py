"""Seeded floor-plan generator: from one corridor to many wings and floors.

A generated building is a spine corridor running east-west with wings branching north or south at
T-junctions. Rooms line both sides of every corridor (and sometimes close a corridor's end), doors
open onto the corridor through a ``wall_thickness`` wall, and every floor shares the same skeleton
so that elevator shafts line up. Numbering schemes vary per building (floor-prefixed sequential
blocks or wing letters such as ``B214``) and per corridor (ascending, descending, odd/even sides,
a U loop). Every junction has a directional sign whose rows list room-number ranges with arrows
correct for a viewer facing it. Posters (distractors), NPCs with roles and knowledge, elevators
(when there are several floors) and a staff directory complete the plan.

Command line (``reasonnav world generate`` delegates here)::

    reasonnav world generate --seed 3 --rooms 120 --floors 2 --wings 4 --out big.yaml
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from reasonnav.labels import RoomLabel, find_ranges, parse_label
from reasonnav.sim.floorplan import (
    Arrow,
    Corridor,
    Door,
    Elevator,
    Floor,
    FloorPlan,
    FloorPlanError,
    Npc,
    Poster,
    Rect,
    Room,
    Sign,
    SignRow,
    Start,
    arrow_yaw,
    dump_floorplan,
    rooms_in_text,
    validate_plan,
)

CORRIDOR_WIDTH = 2.4
"""Metres; the brief's hospital corridors."""
WALL = 0.2
"""Metres between a room and the corridor (or room) beside it."""

_ZONES = ["consultation", "examination", "waiting", "support", "public service", "patient", "office"]
_KINDS = {
    "reception": ["reception", "office"],
    "consultation": ["office"],
    "examination": ["examination", "examination", "office"],
    "waiting": ["waiting"],
    "support": ["storage", "operation", "laboratory"],
    "public service": ["pharmacy", "cafeteria", "restroom", "chapel"],
    "patient": ["patient"],
    "office": ["office"],
    "stairs": ["stairs"],
}
_SURNAMES = [
    "Lee",
    "Patel",
    "Garcia",
    "Nguyen",
    "Cohen",
    "Rossi",
    "Ahmed",
    "Kim",
    "Okafor",
    "Silva",
    "Brown",
    "Novak",
    "Haddad",
    "Ito",
    "Moreau",
    "Schmidt",
    "Larsen",
    "Costa",
    "Mendes",
    "Singh",
    "Yilmaz",
    "Kowalski",
    "Dubois",
    "Tanaka",
    "Ward",
    "Quinn",
    "Reyes",
    "Fischer",
    "Olsen",
    "Bauer",
]
_DEPARTMENTS = [
    "Radiology",
    "Cardiology",
    "Oncology",
    "Pediatrics",
    "Neurology",
    "Orthopedics",
    "Dermatology",
    "Urology",
    "Pharmacy",
    "Laboratory",
    "Admissions",
    "Physiotherapy",
    "Nephrology",
    "Geriatrics",
    "Surgery",
    "Maternity",
    "Psychiatry",
    "Dialysis",
]
_FIRST = ["Ada", "Ben", "Carla", "Dev", "Elif", "Femi", "Gus", "Hana", "Ivo", "Jun", "Kai", "Lena", "Milo", "Nia"]
_POSTERS = [
    "Flu clinic 3-5 pm",
    "Room 12 closed",
    "Visiting hours 10-20",
    "Call 2000 for help",
    "Blood drive 9-11",
    "Wash hands 20 s",
    "Quiet please 22-6",
    "Parking level 2-4",
    "Exit 1 closed",
    "Yoga 6-7 pm",
]


@dataclass(frozen=True)
class Style:
    """A building style: how rooms are labelled, how corridors are numbered, what signs say.

    Attributes:
        name: the ``--style`` name.
        label_format: ``auto`` (the classic draw: floor-prefixed sequential blocks or wing letters),
            ``letters`` (``B214``: wing letter, floor, number per wing), ``dashed`` (``B-214``),
            ``blocks`` (``2-114``: wing number, dash, floor and number), ``dotted`` (``3.027``: floor,
            dot, number), ``plain`` (``3027``), ``rooms`` (plates ``Room 12``, numbered over the whole
            building, no floor digit).
        pattern: numbering along every corridor (``ascending``, ``descending``, ``odd_even``,
            ``loop``); None draws one per corridor.
        wing_pattern: the same for the wings only (None: as ``pattern``).
        suffix_rate: probability that a room beside another becomes its lettered sub-room (``3027A``).
        signs: ``ranges`` (rows list room ranges), ``departments`` (rows name departments, one per
            wing and spine segment; the staff directory links staff to rooms and departments) or
            ``none`` (no signs on any floor).
        elevator: ``spine`` (on the spine corridor) or ``lobby`` (at the far end of the last wing:
            off-centre, in a lobby off the spine).
        elevator_rows: signs also point to the elevator (multi-floor buildings).
        knows_fraction: share of the floor's rooms a nurse knows (patients know a few public rooms).
    """

    name: str
    label_format: str = "auto"
    pattern: str | None = None
    wing_pattern: str | None = None
    suffix_rate: float = 0.0
    signs: str = "ranges"
    elevator: str = "spine"
    elevator_rows: bool = False
    knows_fraction: float = 0.6


STYLES: dict[str, Style] = {
    s.name: s
    for s in (
        Style("classic"),
        Style("letters", label_format="letters", elevator_rows=True),
        Style("dashed", label_format="dashed", elevator_rows=True),
        Style("blocks", label_format="blocks", elevator_rows=True),
        Style("dotted", label_format="dotted", elevator_rows=True),
        Style("suffix", label_format="plain", suffix_rate=0.2, elevator_rows=True),
        Style("rooms", label_format="rooms", elevator_rows=True),
        Style("descending", label_format="plain", pattern="descending", elevator_rows=True),
        Style("oddeven", label_format="plain", pattern="odd_even", elevator_rows=True),
        Style("uwings", label_format="letters", pattern="ascending", wing_pattern="loop", elevator_rows=True),
        Style("nosigns", label_format="plain", signs="none", knows_fraction=0.4),
        Style("lobby", label_format="dashed", elevator="lobby", elevator_rows=True),
        Style("partial", label_format="blocks", knows_fraction=0.25, elevator_rows=True),
        Style("departments", label_format="plain", signs="departments", elevator_rows=True),
    )
}
"""Building styles for ``world generate --style`` (``classic`` is the generator as it always was)."""


@dataclass
class _Slot:
    """A room position in the skeleton (shared by every floor)."""

    rect: Rect
    door: Door
    corridor: int  # index into the skeleton's corridors
    side: int  # 0 / 1 for the two long sides, 2 for the end room
    t: float  # metres along the corridor from its start
    anchor: float  # spine x where the route from this room meets the spine (+-inf for the spine ends)


@dataclass
class _Skeleton:
    corridors: list[Rect] = field(default_factory=list)
    names: list[str] = field(default_factory=list)
    # Per wing corridor: (junction x, +1 north / -1 south); the spine is corridor 0 with None.
    wings: list[tuple[float, int] | None] = field(default_factory=list)
    slots: list[_Slot] = field(default_factory=list)
    elevators: list[tuple[Rect, Door]] = field(default_factory=list)
    signs: list[tuple[float, float, float, float, int]] = field(default_factory=list)  # x, y, facing, jx, wing
    # Per elevator: (corridor index, spine x where its route meets the spine), as for room slots.
    elevator_anchor: list[tuple[int, float]] = field(default_factory=list)


def _r3(rect: Rect) -> Rect:
    return (round(rect[0], 3), round(rect[1], 3), round(rect[2], 3), round(rect[3], 3))


def _widths(rng: np.random.Generator, n: int) -> list[float]:
    return [round(float(rng.uniform(3.2, 6.0)), 1) for _ in range(n)]


def _place_side(start: float, widths: Sequence[float]) -> list[tuple[float, float]]:
    """Consecutive intervals along a side, one wall apart."""
    out, x = [], start
    for w in widths:
        out.append((round(x, 3), round(x + w, 3)))
        x += w + WALL
    return out


def _door_on(length: float, rng: np.random.Generator, wall: str, width: float) -> Door:
    off = float(rng.uniform(0.5 + width / 2, max(length - 0.5 - width / 2, 0.5 + width / 2)))
    off = min(max(round(off, 2), width / 2 + 0.05), length - width / 2 - 0.05)
    return Door(wall=wall, offset=round(off, 2), width=width)


def _build_skeleton(
    rng: np.random.Generator, per_floor: int, wings: int, elevators: int, lobby: bool = False
) -> _Skeleton:
    """Lay out corridors and room slots for ``per_floor`` rooms.

    With ``lobby`` (and at least one wing) the first elevator stands at the far end of the last
    wing instead of on the spine.
    """
    sk = _Skeleton()
    w = CORRIDOR_WIDTH
    depth = round(float(rng.uniform(4.0, 5.5)), 1)
    n_sections = 2 * wings + 1  # spine segments (wings + 1) and wings
    weights = np.array([1.0 if i % 2 == 0 else 2.0 for i in range(n_sections)]) * rng.uniform(0.7, 1.3, n_sections)
    ends = int(rng.integers(0, 3)) if per_floor >= 6 else 0  # spine end rooms (0..2)
    wing_ends = [bool(rng.random() < 0.5) for _ in range(wings)] if per_floor >= 8 else [False] * wings
    if lobby and wings > 0 and elevators > 0:
        wing_ends[-1] = False  # the elevator lobby closes the last wing instead of a room
    side_total = per_floor - ends - sum(wing_ends)
    counts = np.floor(weights / weights.sum() * side_total).astype(int)
    for i in rng.permutation(n_sections)[: side_total - int(counts.sum())]:
        counts[i] += 1
    sides = [rng.choice(np.array([-1, 1])) * 1 for _ in range(wings)]
    sk.corridors.append((0.0, 0.0, 0.0, w))  # spine, x_max fixed below
    sk.names.append("spine")
    sk.wings.append(None)
    x = 0.0
    n_y = (w + WALL, w + WALL + depth)
    s_y = (-WALL - depth, -WALL)
    lobby = lobby and wings > 0 and elevators > 0
    elev_left = elevators - 1 if lobby else elevators
    for k in range(wings + 1):
        n_rooms = int(counts[2 * k])
        north_n = n_rooms // 2 + (int(rng.integers(0, 2)) if n_rooms % 2 else 0)
        items: list[list[tuple[str, float]]] = [
            [("room", wv) for wv in _widths(rng, north_n)],
            [("room", wv) for wv in _widths(rng, n_rooms - north_n)],
        ]
        if elev_left > 0:
            items[int(rng.integers(0, 2))].insert(int(rng.integers(0, 2)), ("elevator", 2.0))
            elev_left -= 1
        seg_start = x + (0.4 if k > 0 else 0.0)
        seg_len = 0.0
        for si, seq in enumerate(items):
            spans = _place_side(seg_start, [wv for _, wv in seq])
            for (kind, _), (a, b) in zip(seq, spans, strict=True):
                if si == 0:
                    rect = (a, n_y[0], b, n_y[1]) if kind == "room" else (a, n_y[0], b, n_y[0] + 2.0)
                    wall_name = "south"
                else:
                    rect = (a, s_y[0], b, s_y[1]) if kind == "room" else (a, s_y[1] - 2.0, b, s_y[1])
                    wall_name = "north"
                if kind == "elevator":
                    sk.elevators.append((rect, Door(wall=wall_name, offset=1.0, width=1.0)))
                    sk.elevator_anchor.append((0, (a + b) / 2))
                else:
                    door = _door_on(b - a, rng, wall_name, 1.0 if rng.random() < 0.8 else 1.2)
                    cx = a + door.offset
                    sk.slots.append(_Slot(rect, door, 0, si, cx, cx))
            if spans:
                seg_len = max(seg_len, spans[-1][1] - seg_start)
        seg_len = max(seg_len, 3.0)
        x = seg_start + seg_len + 0.4
        if k == wings:
            break
        # The wing column: wing rooms hug the wing on both sides.
        jx = round(x + depth + WALL, 3)
        side = int(sides[k])
        wcount = int(counts[2 * k + 1])
        west_n = wcount // 2 + (int(rng.integers(0, 2)) if wcount % 2 else 0)
        ws = [_widths(rng, west_n), _widths(rng, wcount - west_n)]
        base = w + WALL if side > 0 else -WALL
        length = max(max(sum(v) + WALL * len(v) for v in ws), 4.0) + 0.8
        ci = len(sk.corridors)
        if side > 0:
            sk.corridors.append((jx, w, jx + w, round(w + length, 3)))
        else:
            sk.corridors.append((jx, round(-length, 3), jx + w, 0.0))
        sk.names.append(f"wing{k + 1}")
        sk.wings.append((jx + w / 2, side))
        for si, wl in enumerate(ws):
            spans = _place_side(0.0, wl)
            xa, xb = (jx - WALL - depth, jx - WALL) if si == 0 else (jx + w + WALL, jx + w + WALL + depth)
            for a, b in spans:
                if side > 0:
                    rect = (round(xa, 3), round(base + a, 3), round(xb, 3), round(base + b, 3))
                else:
                    rect = (round(xa, 3), round(base - b, 3), round(xb, 3), round(base - a, 3))
                door = _door_on(b - a, rng, "east" if si == 0 else "west", 1.0)
                t = a + door.offset if side > 0 else (b - a) - door.offset + a
                sk.slots.append(_Slot(rect, door, ci, si, t, jx + w / 2))
        if lobby and k == wings - 1:
            # The elevator lobby closes the last wing (no end room there).
            c = sk.corridors[ci]
            if side > 0:
                rect = (jx + 0.2, round(c[3] + WALL, 3), jx + 2.2, round(c[3] + WALL + 2.0, 3))
                door = Door(wall="south", offset=1.0, width=1.0)
            else:
                rect = (jx + 0.2, round(c[1] - WALL - 2.0, 3), jx + 2.2, round(c[1] - WALL, 3))
                door = Door(wall="north", offset=1.0, width=1.0)
            sk.elevators.append((_r3(rect), door))
            sk.elevator_anchor.append((ci, jx + w / 2))
        elif wing_ends[k]:
            c = sk.corridors[ci]
            if side > 0:
                rect = (jx - 0.6, c[3] + WALL, jx + w + 0.6, round(c[3] + WALL + 4.0, 3))
                door = Door(wall="south", offset=0.6 + w / 2, width=1.2)
            else:
                rect = (jx - 0.6, round(c[1] - WALL - 4.0, 3), jx + w + 0.6, c[1] - WALL)
                door = Door(wall="north", offset=0.6 + w / 2, width=1.2)
            sk.slots.append(_Slot(rect, door, ci, 2, length + 1.0, jx + w / 2))
        # The junction sign: on the spine wall opposite the wing, facing the wing.
        if side > 0:
            sk.signs.append((jx + w / 2, 0.15, 90.0, jx + w / 2, ci))
        else:
            sk.signs.append((jx + w / 2, w - 0.15, -90.0, jx + w / 2, ci))
        x = jx + w + WALL + depth + 0.4
    x_end = round(x, 3)
    sk.corridors[0] = (0.0, 0.0, x_end, w)
    if ends >= 1:
        sk.slots.append(
            _Slot((-WALL - 4.0, w / 2 - 2.0, -WALL, w / 2 + 2.0), Door(wall="east", offset=2.0), 0, 2, -1.0, -math.inf)
        )
    if ends >= 2:
        sk.slots.append(
            _Slot(
                (x_end + WALL, w / 2 - 2.0, x_end + WALL + 4.0, w / 2 + 2.0),
                Door(wall="west", offset=2.0),
                0,
                2,
                x_end + 1.0,
                math.inf,
            )
        )
    return sk


def _order(slots: list[tuple[int, _Slot]], pattern: str) -> list[list[int]]:
    """Number positions for one corridor's slots: a list of [slot index] per number, gaps as []."""
    side0 = sorted((s for s in slots if s[1].side == 0), key=lambda s: s[1].t)
    side1 = sorted((s for s in slots if s[1].side == 1), key=lambda s: s[1].t)
    end = [s for s in slots if s[1].side == 2]
    seq: list[list[int]] = []
    if pattern == "odd_even":
        for k in range(max(len(side0), len(side1))):
            seq.append([side0[k][0]] if k < len(side0) else [])
            seq.append([side1[k][0]] if k < len(side1) else [])
    elif pattern == "loop":
        seq = [[i] for i, _ in side0] + [[i] for i, _ in reversed(side1)]
    else:
        both = sorted(side0 + side1, key=lambda s: s[1].t)
        seq = [[i] for i, _ in both]
        if pattern == "descending":
            seq.reverse()
    # Drop trailing gaps; end rooms close the block.
    while seq and not seq[-1]:
        seq.pop()
    seq += [[i] for i, _ in end]
    return seq


def _label_text(fmt: str, ci: int, level: int, counter: int, width: int) -> str:
    """A room's label in a style's format (corridor ``ci``, floor ``level``, ``counter`` along it)."""
    letter = chr(ord("A") + ci)
    if fmt == "letters":
        return f"{letter}{level}{counter:0{width}d}"
    if fmt == "dashed":
        return f"{letter}-{level}{counter:0{width}d}"
    if fmt == "blocks":
        return f"{ci + 1}-{level}{counter:0{width}d}"
    if fmt == "dotted":
        return f"{level}.{counter:03d}"
    return f"{level}{counter:0{width}d}"


def _split_key(number: str) -> tuple[str, int, str]:
    """(series, number, suffix) of a label, for ordering and for runs of one series."""
    lab = parse_label(number)
    if lab is None:
        return number, 0, ""
    return f"{lab.prefix}{lab.block}", lab.number, lab.suffix


def _range_end(number: str) -> str:
    """A range end as printed: a sub-room's letter dropped (``3020-3027`` covers ``3027A``)."""
    lab = parse_label(number)
    if lab is None or not lab.suffix:
        return number
    return str(RoomLabel(lab.prefix, lab.block, lab.number, lab.digits, "", lab.sep))


def _runs(members: set[str], ordered: Sequence[str]) -> list[str]:
    """Maximal runs of ``members`` in the floor's number order, as ``a-b`` or ``a``."""
    runs: list[list[str]] = []
    current: list[str] = []
    for num in ordered:
        if num in members and (not current or _split_key(current[0])[0] == _split_key(num)[0]):
            current.append(num)
            continue
        if current:
            runs.append(current)
        current = [num] if num in members else []
    if current:
        runs.append(current)
    def text(r: list[str]) -> str:
        if len(r) == 1:
            return r[0]
        a, b = _range_end(r[0]), _range_end(r[-1])
        # "1-101 to 1-120" and "86 to 101": a dash would read as one label ("86-101") or be ambiguous.
        dashed = f"{a}-{b}"
        ranges = find_ranges(dashed)
        return dashed if "-" not in a and len(ranges) == 1 and ranges[0].lo != ranges[0].hi else f"{a} to {b}"

    def exact(r: list[str]) -> bool:
        return set(rooms_in_text(text(r), ordered)) <= members

    out: list[str] = []
    for r in runs:
        # A range whose end is a sub-room (or has one in another direction) would cover rooms
        # that are not in this direction: peel such ends off as single labels.
        head: list[str] = []
        tail: list[str] = []
        while len(r) > 1 and not exact(r):
            if len(tail) <= len(head):
                tail.insert(0, r[-1])
                r = r[:-1]
            else:
                head.append(r[0])
                r = r[1:]
        out += head + [text(r)] + tail
    return out


def _arrow_for(facing: float, direction: float) -> Arrow:
    for arrow in ("forward", "backwards", "left", "right"):
        d = (arrow_yaw(facing, arrow) - direction + 180.0) % 360.0 - 180.0
        if abs(d) < 1.0:
            return arrow  # type: ignore[return-value]
    raise AssertionError(f"no arrow points {direction} deg from a sign facing {facing} deg")


def generate(
    seed: int, rooms: int = 40, floors: int = 1, wings: int | None = None, style: str = "classic"
) -> FloorPlan:
    """Generate a valid, seeded building.

    Args:
        seed: random seed; the same arguments always give the same plan.
        rooms: total number of rooms over all floors (>= 2 per floor).
        floors: storeys (levels 1..floors); an elevator joins them when > 1.
        wings: wings branching off the spine corridor on each floor (0 = a single corridor);
            chosen from the rooms per floor when omitted.
        style: a :data:`STYLES` name (label format, numbering, signs, elevator place); ``classic``
            draws everything from the seed as the generator always did.

    Returns:
        A plan that passes :func:`reasonnav.sim.floorplan.validate_plan`.

    Raises:
        ValueError: arguments out of range.
    """
    if floors < 1 or floors > 20:
        raise ValueError(f"floors must be within 1..20 (got {floors})")
    if rooms < 2 * floors:
        raise ValueError(f"rooms must be at least 2 per floor (got {rooms} for {floors} floors)")
    if rooms > 2000:
        raise ValueError(f"rooms must be at most 2000 (got {rooms})")
    per = [rooms // floors + (1 if i < rooms % floors else 0) for i in range(floors)]
    if wings is None:
        wings = int(np.clip(round(per[0] / 14) - 1, 0, 8))
    if wings < 0 or wings > 30:
        raise ValueError(f"wings must be within 0..30 (got {wings})")
    if style not in STYLES:
        raise ValueError(f"unknown style {style!r}; choose one of {', '.join(STYLES)}")
    st = STYLES[style]
    if st.signs == "departments" and wings == 0 and per[0] >= 6:
        wings = 1  # departments are wings and spine segments: a single corridor would have one
    if st.label_format == "rooms" and rooms > 999:
        raise ValueError(f"style 'rooms' numbers the whole building 1..999 (got {rooms} rooms)")
    wings = min(wings, max(per[0] // 3, 0))
    rng = np.random.default_rng(seed)
    n_elev = 0 if floors == 1 else (1 if per[0] <= 80 else 2)
    sk = _build_skeleton(rng, per[0], wings, n_elev, lobby=st.elevator == "lobby")
    levels = list(range(1, floors + 1))
    scheme = "letters" if (wings > 0 and rng.random() < 0.35) else "sequential"
    with_zone_words = bool(rng.random() < 0.5)
    corridor_pattern = [str(rng.choice(["ascending", "descending", "odd_even", "loop"])) for _ in sk.corridors]
    # The style's own draws come from a second stream, so the classic buildings stay as they were.
    srng = np.random.default_rng([seed, 17])
    fmt = st.label_format
    if fmt == "auto":
        fmt = "letters" if scheme == "letters" else "plain"
    else:
        scheme = "sequential" if fmt in ("plain", "dotted", "rooms") else "letters"
    for ci in range(len(corridor_pattern)):
        pattern = st.wing_pattern if (ci > 0 and st.wing_pattern) else st.pattern
        if pattern:
            corridor_pattern[ci] = pattern
    global_counter = 1
    if st.signs == "departments":
        # One department per wing and per spine segment between junctions.
        names = list(srng.permutation(_DEPARTMENTS))
        junctions = sorted(w[0] for w in sk.wings if w is not None)
        n_seg = len(junctions) + 1
        seg_names = [str(names[k % len(names)]) for k in range(n_seg)]
        wing_names = [str(names[(n_seg + k) % len(names)]) for k in range(len(sk.corridors))]

        def department(slot: _Slot) -> str:
            if slot.corridor > 0:
                return wing_names[slot.corridor]
            return seg_names[sum(1 for j in junctions if j < slot.anchor)]
    zone_of = ["reception"] + [_ZONES[int(i)] for i in rng.integers(0, len(_ZONES), len(sk.corridors) - 1)]
    if len(sk.corridors) > 1 and "consultation" not in zone_of:
        zone_of[1] = "consultation"
    surnames = list(rng.permutation(_SURNAMES))
    plan_floors: list[Floor] = []
    staff: dict[str, str] = {}
    uid = 0
    for fi, level in enumerate(levels):
        frng = np.random.default_rng([seed, level])
        keep = set(range(len(sk.slots)))
        drop = len(sk.slots) - per[fi]
        if drop > 0:
            keep -= {int(i) for i in frng.choice(len(sk.slots), drop, replace=False)}
        numbers: dict[int, str] = {}
        counter = 1
        for ci in range(len(sk.corridors)):
            mine = [(i, s) for i, s in enumerate(sk.slots) if s.corridor == ci and i in keep]
            seq = _order(mine, corridor_pattern[ci])
            if scheme == "letters":
                counter = 1
            width = 2 if (scheme == "letters" and len(seq) < 99) or (scheme != "letters" and per[fi] < 99) else 3
            previous: str | None = None
            for entry in seq:
                sub = bool(entry) and previous is not None and st.suffix_rate > 0 and srng.random() < st.suffix_rate
                for i in entry:
                    if sub:
                        numbers[i] = f"{previous}A"  # a sub-room of the room before it
                    elif fmt == "rooms":
                        numbers[i] = str(global_counter + 10)
                    else:
                        numbers[i] = _label_text(fmt, ci, level, counter, width)
                if sub:
                    previous = None
                    continue
                if entry:
                    previous = numbers[entry[-1]]
                counter += 1
                global_counter += 1
        floor_rooms: list[Room] = []
        for i in sorted(numbers, key=lambda i: _split_key(numbers[i])):
            s = sk.slots[i]
            zone = "stairs" if s.side == 2 and frng.random() < 0.6 else zone_of[s.corridor]
            if st.signs == "departments":
                zone = department(s)
            kinds = _KINDS.get(zone, ["office", "examination", "office"])
            floor_rooms.append(
                Room(
                    number=numbers[i],
                    rect=_r3(s.rect),
                    door=s.door,
                    zone=zone,
                    kind=str(kinds[int(frng.integers(0, len(kinds)))]),
                    label_side="right" if frng.random() < 0.5 else "left",
                    label=f"Room {numbers[i]}" if fmt == "rooms" else None,
                )
            )
        ordered = [r.number for r in floor_rooms]
        slot_of = {numbers[i]: sk.slots[i] for i in numbers}
        # Doctors' offices and the staff directory.
        offices = [r for r in floor_rooms if r.kind == "office"]
        n_doc = min(len(offices), max(1, len(floor_rooms) // 12))
        doctor_rooms = [offices[int(j)] for j in frng.choice(len(offices), n_doc, replace=False)] if offices else []
        doctors: list[str] = []
        for r in doctor_rooms:
            name = f"Dr. {surnames.pop(0)}" if surnames else f"Dr. Staff{uid}"
            uid += 1
            r.occupant = name
            staff[name] = r.number
            doctors.append(r.number)
        signs = (
            []
            if st.signs == "none"
            else _make_signs(
                sk, level, floor_rooms, ordered, slot_of, with_zone_words, st.elevator_rows and floors > 1,
                departments=st.signs == "departments",
            )
        )
        taken = [(s.pos[0], s.pos[1]) for s in signs]
        posters = _make_posters(frng, sk, level, floor_rooms, taken)
        npcs = _make_npcs(frng, sk, level, floor_rooms, doctors, doctor_rooms, taken, st.knows_fraction)
        corridors = [Corridor(id=f"F{level}_{n}", rect=_r3(r)) for n, r in zip(sk.names, sk.corridors, strict=True)]
        plan_floors.append(
            Floor(level=level, corridors=corridors, rooms=floor_rooms, signs=signs, posters=posters, npcs=npcs)
        )
    elevators = [
        Elevator(id=f"E{k + 1}", rect=_r3(rect), door=door, floors=levels)
        for k, (rect, door) in enumerate(sk.elevators)
    ]
    spine = sk.corridors[0]
    start_x = round(float(rng.uniform(1.0, min(spine[2] - 1.0, 12.0))), 2)
    start_floor = next(f for f in plan_floors if f.level == levels[0])
    start_x = _start_clear_of_people(start_x, CORRIDOR_WIDTH / 2, start_floor.npcs, spine)
    # Never start inside a person: step along the spine until 0.7 m clear of everyone on the floor.
    people = [n.pos for n in plan_floors[0].npcs]
    for dx in [0.0] + [k * sgn * 0.25 for k in range(1, 40) for sgn in (1, -1)]:
        x = round(start_x + dx, 2)
        if 1.0 <= x <= spine[2] - 1.0 and all(math.hypot(x - px, CORRIDOR_WIDTH / 2 - py) >= 0.7 for px, py in people):
            start_x = x
            break
    plan = FloorPlan(
        name=f"gen_s{seed}_r{rooms}_f{floors}_w{wings}" + (f"_{style}" if style != "classic" else ""),
        description=(
            f"Generated by reasonnav.sim.generator (seed {seed}, {rooms} rooms, {floors} floors, {wings} wings, "
            f"{scheme} numbering" + (f", style {style}, {fmt} labels)." if style != "classic" else ").")
        ),
        floors=plan_floors,
        elevators=elevators,
        staff=staff,
        start=Start(floor=levels[0], x=start_x, y=CORRIDOR_WIDTH / 2, yaw=float(rng.choice([0.0, 180.0]))),
    )
    try:
        return validate_plan(plan, source=plan.name)
    except FloorPlanError as exc:  # a generator bug, not bad input
        raise RuntimeError(f"generator produced an invalid plan: {exc}") from exc


def _start_clear_of_people(x: float, y: float, npcs: Sequence[Npc], spine: Rect, clearance: float = 1.0) -> float:
    """The start x nearest ``x`` along the spine that is ``clearance`` metres from every person on the floor.

    The robot must not start inside an NPC (``world generate --seed 3 --rooms 40`` once did, 4 cm off).
    """
    lo, hi = spine[0] + 1.0, spine[2] - 1.0
    for k in range(0, 2 * int((hi - lo) / 0.25) + 2):
        cand = round(x + (k + 1) // 2 * 0.25 * (1 if k % 2 else -1), 2)
        if lo <= cand <= hi and all(math.dist(n.pos, (cand, y)) >= clearance for n in npcs):
            return cand
    return x


def _make_signs(
    sk: _Skeleton,
    level: int,
    floor_rooms: list[Room],
    ordered: list[str],
    slot_of: dict[str, _Slot],
    zone_words: bool,
    elevator_rows: bool = False,
    departments: bool = False,
) -> list[Sign]:
    """One sign per junction (or one on the spine when there are no wings), rows by direction.

    With ``elevator_rows`` every sign also has an ``Elevator`` row pointing to the nearest elevator;
    with ``departments`` the rows name the departments (room zones) that way instead of ranges.
    """
    zone_by_number = {r.number: r.zone for r in floor_rooms}
    specs = list(sk.signs)
    if not specs:
        # A single corridor: a side-wall sign between two doors near the middle.
        spine = sk.corridors[0]
        xs = sorted(s.t for s in slot_of.values() if s.corridor == 0 and s.side == 0)
        cands = [(a + b) / 2 for a, b in zip(xs, xs[1:], strict=False) if b - a > 2.0]
        sx = (
            min(cands, key=lambda c: abs(c - spine[2] / 2))
            if cands
            else (xs[0] - 1.2 if xs and xs[0] > 2.0 else spine[2] / 2)
        )
        specs = [(round(sx, 3), CORRIDOR_WIDTH - 0.15, -90.0, round(sx, 3), -1)]
    out: list[Sign] = []
    for k, (x, y, facing, jx, wing) in enumerate(specs):
        groups: dict[float, set[str]] = {}
        for num, s in slot_of.items():
            if wing >= 0 and s.corridor == wing:
                direction = 90.0 if sk.wings[wing][1] > 0 else -90.0  # type: ignore[index]
            elif s.anchor < jx:
                direction = 180.0
            else:
                direction = 0.0
            groups.setdefault(direction, set()).add(num)
        rows: list[SignRow] = []
        for direction in sorted(groups, key=lambda d: (d != 90.0 and d != -90.0, d)):
            arrow = _arrow_for(facing, direction)
            if departments:
                for dept in sorted({zone_by_number[n] for n in groups[direction]}):
                    rows.append(SignRow(arrow=arrow, text=dept))
                continue
            for run in _runs(groups[direction], ordered):
                text = run
                if zone_words:
                    zones = {zone_by_number[n] for n in rooms_in_text(run, ordered)}
                    if len(zones) == 1:
                        text += " " + zones.pop().capitalize()
                rows.append(SignRow(arrow=arrow, text=text))
        if elevator_rows and sk.elevator_anchor:
            ci_e, ax = sk.elevator_anchor[0]
            if wing >= 0 and ci_e == wing:
                direction = 90.0 if sk.wings[wing][1] > 0 else -90.0  # type: ignore[index]
            else:
                direction = 180.0 if ax < jx else 0.0
            rows.append(SignRow(arrow=_arrow_for(facing, direction), text="Elevator"))
        out.append(Sign(id=f"F{level}_S{k + 1}", pos=(round(x, 3), round(y, 3)), facing=facing, rows=rows))
    return out


def _wall_spots(sk: _Skeleton, floor_rooms: list[Room]) -> list[tuple[float, float, float]]:
    """Candidate plate positions (x, y, facing) on corridor side walls, clear of doors and openings."""
    spots: list[tuple[float, float, float]] = []
    doors: list[tuple[float, float]] = []
    for r in floor_rooms:
        x0, y0, x1, y1 = r.rect
        d = r.door
        doors.append((x0 + d.offset, y0) if d.wall in ("north", "south") else (x0, y0 + d.offset))
        if d.wall == "north":
            doors[-1] = (x0 + d.offset, y1)
        if d.wall == "east":
            doors[-1] = (x1, y0 + d.offset)
    for rect, d in sk.elevators:
        doors.append((rect[0] + d.offset, rect[1] if d.wall == "south" else rect[3]))
    for ci, (x0, y0, x1, y1) in enumerate(sk.corridors):
        horizontal = (x1 - x0) > (y1 - y0)
        n = int((max(x1 - x0, y1 - y0) - 1.2) // 1.5)
        for j in range(n):
            t = 0.6 + 0.75 + 1.5 * j
            for side in (0, 1):
                if horizontal:
                    p = (x0 + t, y1 - 0.15 if side == 0 else y0 + 0.15, -90.0 if side == 0 else 90.0)
                    near_door = any(abs(dx - p[0]) < 1.2 and abs(dy - p[1]) < 0.6 for dx, dy in doors)
                    opening = any(
                        o != ci and c[0] - 0.5 <= p[0] <= c[2] + 0.5 and c[1] - 0.5 <= p[1] <= c[3] + 0.5
                        for o, c in enumerate(sk.corridors)
                    )
                else:
                    p = (x0 + 0.15 if side == 0 else x1 - 0.15, y0 + t, 0.0 if side == 0 else 180.0)
                    near_door = any(abs(dy - p[1]) < 1.2 and abs(dx - p[0]) < 0.6 for dx, dy in doors)
                    opening = any(
                        o != ci and c[0] - 0.5 <= p[0] <= c[2] + 0.5 and c[1] - 0.5 <= p[1] <= c[3] + 0.5
                        for o, c in enumerate(sk.corridors)
                    )
                if not near_door and not opening:
                    spots.append((round(p[0], 3), round(p[1], 3), p[2]))
    return spots


def _far(p: tuple[float, float], taken: list[tuple[float, float]], d: float) -> bool:
    return all(math.hypot(p[0] - q[0], p[1] - q[1]) >= d for q in taken)


def _make_posters(
    rng: np.random.Generator, sk: _Skeleton, level: int, floor_rooms: list[Room], taken: list[tuple[float, float]]
) -> list[Poster]:
    spots = _wall_spots(sk, floor_rooms)
    want = int(np.clip(len(floor_rooms) // 12 + 1, 1, 6))
    out: list[Poster] = []
    for j in rng.permutation(len(spots)):
        if len(out) >= want:
            break
        x, y, facing = spots[int(j)]
        if _far((x, y), taken, 2.0):
            taken.append((x, y))
            text = _POSTERS[int(rng.integers(0, len(_POSTERS)))]
            out.append(Poster(id=f"F{level}_P{len(out) + 1}", pos=(x, y), facing=facing, text=text))
    return out


def _make_npcs(
    rng: np.random.Generator,
    sk: _Skeleton,
    level: int,
    floor_rooms: list[Room],
    doctors: list[str],
    doctor_rooms: list[Room],
    taken: list[tuple[float, float]],
    knows_fraction: float = 0.6,
) -> list[Npc]:
    """People on a floor: its doctors, nurses who know ``knows_fraction`` of its rooms, patients."""
    want = int(np.clip(len(floor_rooms) // 4, 2, 12))
    numbers = [r.number for r in floor_rooms]
    public = [r.number for r in floor_rooms if r.zone in ("waiting", "public service", "reception")]
    out: list[Npc] = []
    placed: list[tuple[float, float]] = []
    tries = 0
    while len(out) < want and tries < 50 * want:
        tries += 1
        ci = int(rng.integers(0, len(sk.corridors)))
        x0, y0, x1, y1 = sk.corridors[ci]
        if (x1 - x0) > (y1 - y0):
            p = (round(float(rng.uniform(x0 + 1.0, x1 - 1.0)), 2), round((y0 + y1) / 2, 2))
        else:
            p = (round((x0 + x1) / 2, 2), round(float(rng.uniform(y0 + 1.0, y1 - 1.0)), 2))
        if not (_far(p, taken, 2.0) and _far(p, placed, 1.5)):
            continue
        k = len(out)
        if k < len(doctor_rooms):
            role, name = "doctor", str(doctor_rooms[k].occupant)
            knows = [doctor_rooms[k].number] + [d for d in doctors if d != doctor_rooms[k].number]
        elif k % 3 == 0 or k == len(doctor_rooms):
            role, name = "nurse", f"Nurse {_SURNAMES[int(rng.integers(0, len(_SURNAMES)))]}"
            many = [
                numbers[int(j)]
                for j in sorted(rng.choice(len(numbers), max(1, int(knows_fraction * len(numbers))), replace=False))
            ]
            knows = list(dict.fromkeys(doctors + many))
        else:
            role, name = "patient", _FIRST[int(rng.integers(0, len(_FIRST)))]
            pool = public or numbers
            n_known = min(len(pool), 4 if knows_fraction >= 0.6 else 2)  # partial knowledge: fewer rooms
            knows = [pool[int(j)] for j in sorted(rng.choice(len(pool), n_known, replace=False))]
        placed.append(p)
        out.append(
            Npc(
                id=f"F{level}_npc{k + 1}",
                name=name,
                role=role,
                pos=p,
                yaw=float(rng.choice([0.0, 90.0, 180.0, -90.0])),
                knows=knows,
            )
        )
    return out


# ----------------------------------------------------------------------------------------------
# Checking sign arrows by route
# ----------------------------------------------------------------------------------------------


def sign_direction_problems(
    plan: FloorPlan, resolution: float = 0.2, step: float = 1.5, slack: float = 0.3
) -> list[str]:
    """Check every sign row's arrow against the shortest route to the rooms it names.

    For each sign, a viewer stands 1 m in front of it. For each of the four arrow directions, the
    point ``step`` metres from the viewer that way (if free) is a candidate first step. A row is
    correct when, for every room its text names (on the sign's floor; rooms on other floors are
    reached through the nearest elevator door), the candidate along the row's arrow is within
    ``slack`` metres of the shortest corridor route among the candidates.

    Routes are geodesic distances over the corridors (rooms are dead ends reached through their
    door), computed on a ``resolution`` metre grid with 8-connected Dijkstra.

    Args:
        plan: a validated plan.
        resolution: grid cell, metres.
        step: metres of the candidate first steps.
        slack: metres of tolerance.

    Returns:
        One line per wrong (sign, row, room), empty when every arrow is right.
    """
    all_numbers = [r.number for f in plan.floors for r in f.rooms]
    problems: list[str] = []
    for floor in plan.floors:
        problems += _floor_sign_problems(plan, floor, all_numbers, resolution, step, slack)
    return problems


def _floor_sign_problems(
    plan: FloorPlan, floor: Floor, all_numbers: list[str], resolution: float, step: float, slack: float
) -> list[str]:
    """:func:`sign_direction_problems` for one floor."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    from reasonnav.sim.layout import door_outside

    problems: list[str] = []
    if not floor.signs:
        return problems
    rects = [c.rect for c in floor.corridors]
    bx0 = min(r[0] for r in rects) - 1.0
    by0 = min(r[1] for r in rects) - 1.0
    bx1 = max(r[2] for r in rects) + 1.0
    by1 = max(r[3] for r in rects) + 1.0
    w = int(math.ceil((bx1 - bx0) / resolution))
    h = int(math.ceil((by1 - by0) / resolution))
    cx = bx0 + (np.arange(w) + 0.5) * resolution
    cy = by0 + (np.arange(h) + 0.5) * resolution
    free = np.zeros((h, w), dtype=bool)
    for r in rects:
        free |= ((cy[:, None] >= r[1]) & (cy[:, None] <= r[3])) & ((cx[None, :] >= r[0]) & (cx[None, :] <= r[2]))
    idx = -np.ones((h, w), dtype=np.int64)
    idx[free] = np.arange(int(free.sum()))
    rows_i, cols_i, wts = [], [], []
    for dr, dc, cost in ((0, 1, 1.0), (1, 0, 1.0), (1, 1, math.sqrt(2)), (1, -1, math.sqrt(2))):
        # Pairs (r, c) -> (r + dr, c + dc); dr >= 0.
        a = idx[0 : h - dr, max(0, -dc) : w - max(0, dc)]
        b = idx[dr:h, max(0, dc) : w + min(0, dc)]
        ok = (a >= 0) & (b >= 0)
        rows_i.append(a[ok])
        cols_i.append(b[ok])
        wts.append(np.full(int(ok.sum()), cost * resolution))
    n = int(free.sum())
    graph = coo_matrix((np.concatenate(wts), (np.concatenate(rows_i), np.concatenate(cols_i))), shape=(n, n))

    free_rr, free_cc = np.nonzero(free)

    def cell(x: float, y: float, yaw: float = 0.0) -> int:
        # Door outside points sit on a corridor edge: step a little further out of the room.
        x, y = x + 0.5 * resolution * math.cos(yaw), y + 0.5 * resolution * math.sin(yaw)
        c = int((x - bx0) / resolution)
        r = int((y - by0) / resolution)
        if 0 <= r < h and 0 <= c < w and idx[r, c] >= 0:
            return int(idx[r, c])
        k = int(np.argmin((cx[free_cc] - x) ** 2 + (cy[free_rr] - y) ** 2))
        return int(idx[free_rr[k], free_cc[k]])

    elevator_cells = [
        cell(*door_outside(e.rect, e.door, plan.wall_thickness)) for e in plan.elevators if floor.level in e.floors
    ]
    for sign in floor.signs:
        fy = math.radians(sign.facing)
        vx, vy = sign.pos[0] + math.cos(fy), sign.pos[1] + math.sin(fy)
        cands: dict[str, int] = {}
        for arrow in ("forward", "backwards", "left", "right"):
            a = math.radians(arrow_yaw(sign.facing, arrow))  # type: ignore[arg-type]
            px, py = vx + step * math.cos(a), vy + step * math.sin(a)
            c, r = int((px - bx0) / resolution), int((py - by0) / resolution)
            if 0 <= r < h and 0 <= c < w and free[r, c]:
                cands[arrow] = int(idx[r, c])
        names = list(cands)
        dist = dijkstra(graph, directed=False, indices=[cands[a] for a in names])
        for row in sign.rows:
            if row.arrow not in cands:
                problems.append(f"{sign.id} row {row.text!r}: arrow {row.arrow} points into a wall")
                continue
            if row.text.strip().lower() in ("elevator", "elevators", "lift", "lifts"):
                # An elevator row is right when its arrow starts the shortest route to an elevator.
                if not elevator_cells:
                    problems.append(f"{sign.id} row {row.text!r}: no elevator on this floor")
                    continue
                ok = False
                for t in elevator_cells:
                    d = {a: float(dist[k, t]) for k, a in enumerate(names)}
                    ok = ok or d[row.arrow] <= min(d.values()) + slack
                if not ok:
                    problems.append(f"{sign.id} row {row.text!r}: the arrow {row.arrow} leads to no elevator first")
                continue
            named = rooms_in_text(row.text, all_numbers)
            if not named:
                # A department row names the rooms of that department (zone) on this floor.
                named = [r.number for r in floor.rooms if r.zone and r.zone.lower() == row.text.strip().lower()]
            for num in named:
                f2, room = plan.room(num)
                if f2.level == floor.level:
                    targets = [cell(*door_outside(room.rect, room.door, plan.wall_thickness))]
                else:
                    targets = elevator_cells
                if not targets:
                    problems.append(f"{sign.id} row {row.text!r}: room {num} is on another floor with no elevator")
                    continue
                d = {a: float(min(dist[k, t] for t in targets)) for k, a in enumerate(names)}
                best = min(d, key=d.__getitem__)
                if d[row.arrow] > d[best] + slack:
                    problems.append(
                        f"{sign.id} row {row.text!r}: room {num} is reached going {best}, not {row.arrow} "
                        f"({d[row.arrow]:.1f} m vs {d[best]:.1f} m)"
                    )
    return problems


# ----------------------------------------------------------------------------------------------
# Command line
# ----------------------------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    """The ``reasonnav world generate`` argument parser."""
    p = argparse.ArgumentParser(
        prog="reasonnav world generate",
        description=(
            "Generate a seeded building floor plan (YAML or JSON) for the reasonnav simulator: a spine "
            "corridor with wings, rooms with numbered doors, directional signs at junctions, posters, "
            "NPCs, elevators when there are several floors, and a staff directory."
        ),
    )
    p.add_argument("--seed", type=int, required=True, help="random seed (same arguments, same building)")
    p.add_argument("--rooms", type=int, default=40, help="total rooms over all floors (default 40)")
    p.add_argument("--floors", type=int, default=1, help="storeys, joined by elevators when > 1 (default 1)")
    p.add_argument(
        "--wings",
        type=int,
        default=None,
        help="wings off the spine corridor per floor (0 = one corridor; default: from --rooms)",
    )
    p.add_argument(
        "--style",
        default="classic",
        choices=list(STYLES),
        help="building style: label format, numbering, signs, elevator place (default classic)",
    )
    p.add_argument("--out", type=Path, required=True, help="output file, .yaml/.yml or .json")
    return p


def main(argv: list[str] | None = None) -> int:
    """Run ``reasonnav world generate``; returns the process exit status."""
    args = build_parser().parse_args(argv)
    if args.out.suffix.lower() not in (".yaml", ".yml", ".json"):
        print(f"error: --out must end in .yaml, .yml or .json (got {args.out})", file=sys.stderr)
        return 2
    try:
        plan = generate(args.seed, rooms=args.rooms, floors=args.floors, wings=args.wings, style=args.style)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    try:
        dump_floorplan(plan, args.out)
    except OSError as exc:
        print(f"error: cannot write {args.out}: {exc}", file=sys.stderr)
        return 1
    n_rooms = sum(len(f.rooms) for f in plan.floors)
    n_signs = sum(len(f.signs) for f in plan.floors)
    n_npcs = sum(len(f.npcs) for f in plan.floors)
    print(
        f"wrote {args.out}: {plan.name}, {len(plan.floors)} floor(s), {n_rooms} rooms, "
        f"{len(plan.floors[0].corridors)} corridors/floor, {n_signs} signs, {n_npcs} NPCs, "
        f"{len(plan.elevators)} elevator(s)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
