"""Symbolic landmark chooser for the offline backend (the job of prompt 1 without a VLM).

It reasons over the same structured snapshot the VLM sees as JSON, plus landmark positions and
the robot's own occupancy map (path distances), in the order the paper's prompt asks for:

1. **Elevator** when the target's floor differs from the current floor.
2. **Signs** ("If directions are available in the json, follow those directions. This will take
   precedence"): of the visited signs whose rows list the target (a range like ``3026-3040`` or the
   number itself), a sign that points at another such sign is superseded by it (the robot got there
   by following it); the nearest remaining sign gives the direction. Until a sign has told the way,
   an unread sign nearby is read first; while following one, an unread sign further along (at the
   next junction) is read.
3. **Door-number patterns** ("following ascending/descending door number patterns ... skip doors"):
   two read doors on the same wall give a gradient per metre; the spot where the target should be
   is extrapolated (at most 40 m) and the unvisited door or frontier nearest it is chosen. A spot
   the robot has already looked at with nothing left near it is a failed prediction and is dropped.
4. **People's notes** ("go North ...", "about 20 m"): a note with distances puts the target at a
   spot (it sharpens a sign's direction); a vague note ("Go South") gives a direction only when no
   sign does. With neither, read door numbers on one wall still give the way along it.
5. **Following a direction** along the corridor, as a person does: read a door to see where the
   numbering is; while the numbers are outside the target's range (the sign row's, or within 4 of
   the target), skip ahead up to 12 m along the corridor; inside the range, read the doors one by one.
6. **Ask** an unvisited person nearby (or read an unvisited sign nearby) when nothing is known.
7. Otherwise the **nearest** unvisited door or frontier by path distance on the occupancy grid when
   one is given (Euclidean otherwise).

It never chooses a visited landmark, nor a second landmark for a door already read.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from reasonnav.labels import RoomLabel, parse_label, row_covers, row_span
from reasonnav.perception.landmarks import (
    CARDINALS,
    DOOR,
    ELEVATOR,
    FRONTIER,
    PERSON,
    SIGN,
    Landmark,
    Snapshot,
    cardinal_to_yaw,
)
from reasonnav.types import OccupancyGrid, Pose2D, wrap_angle
from reasonnav.vlm.cues.department import goal_department, names_department
from reasonnav.vlm.cues.floor import elevator_sign
from reasonnav.vlm.cues.series import series_evidence

DIRECTORY = "directory"
"""The staff directory's landmark category (registered by reasonnav.skills.directory)."""


class ReasonerError(ValueError):
    """The reasoner cannot choose (no unvisited landmark, or a bad target)."""


# ----------------------------------------------------------------------------------------------
# Target numbers and sign ranges
# ----------------------------------------------------------------------------------------------


# One parser for every label format (``N117``, ``B-219``, ``1-101``, ``3.027``, ``3027A``,
# ``Room 12``): numbers are compared only within one series (prefix, block).
RoomNumber = RoomLabel
parse_room_number = parse_label
text_mentions = row_covers


# ----------------------------------------------------------------------------------------------
# Notes in cardinal directions
# ----------------------------------------------------------------------------------------------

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


# ----------------------------------------------------------------------------------------------
# Distances
# ----------------------------------------------------------------------------------------------


class PathDistances:
    """Shortest-path distances (metres) from the robot over the occupancy grid.

    Unknown cells are traversable (frontiers border them); occupied cells are not. The grid is
    pooled to at most ``max_cells`` cells along its longer side for speed. Landmarks inside
    obstacles (doors in a wall, people) are looked up at the nearest traversable cell.
    """

    def __init__(self, grid: OccupancyGrid, start: tuple[float, float], cell: float = 0.25, max_cells: int = 480):
        from scipy import ndimage

        res = grid.resolution
        factor = max(1, int(round(cell / res)))
        h, w = grid.shape
        factor = max(factor, int(math.ceil(max(h, w) / max_cells)))
        hh, ww = (h + factor - 1) // factor, (w + factor - 1) // factor
        occ = np.zeros((hh * factor, ww * factor), dtype=bool)
        occ[:h, :w] = grid.occupied_mask()
        blocked = occ.reshape(hh, factor, ww, factor).any(axis=(1, 3))
        self.res = res * factor
        self.origin = grid.origin
        self.shape = (hh, ww)
        self._free = ~blocked
        # Nearest traversable cell for every cell (for endpoints in walls).
        _, (iy, ix) = ndimage.distance_transform_edt(blocked, return_indices=True)
        self._near = (iy, ix)
        self.dist = self._dijkstra(self._snap(start))

    def _cell(self, xy: tuple[float, float]) -> tuple[int, int]:
        r = int(math.floor((xy[1] - self.origin[1]) / self.res))
        c = int(math.floor((xy[0] - self.origin[0]) / self.res))
        return r, c

    def _snap(self, xy: tuple[float, float]) -> tuple[int, int] | None:
        r, c = self._cell(xy)
        if not (0 <= r < self.shape[0] and 0 <= c < self.shape[1]):
            return None
        return int(self._near[0][r, c]), int(self._near[1][r, c])

    def _dijkstra(self, start: tuple[int, int] | None) -> np.ndarray:
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import dijkstra

        hh, ww = self.shape
        dist = np.full(self.shape, np.inf)
        if start is None:
            return dist
        free = self._free
        idx = np.arange(hh * ww).reshape(hh, ww)
        rows, cols, weights = [], [], []
        for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
            # Pairs (cell, cell + (dr, dc)) with both cells free; edges are added both ways.
            r0, r1 = 0, hh - dr
            c0, c1 = max(0, -dc), ww - max(0, dc)
            a = idx[r0:r1, c0:c1]
            b = idx[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
            ok = free[r0:r1, c0:c1] & free[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
            a, b = a[ok], b[ok]
            w = math.hypot(dr, dc)
            rows += [a, b]
            cols += [b, a]
            weights += [np.full(a.size, w), np.full(a.size, w)]
        graph = csr_matrix(
            (np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))), shape=(hh * ww, hh * ww)
        )
        d = dijkstra(graph, directed=True, indices=int(idx[start]))
        return d.reshape(hh, ww) * self.res

    def to(self, xy: tuple[float, float]) -> float:
        """Path length in metres from the robot to ``xy`` (inf if unreachable or off the grid)."""
        cell = self._snap(xy)
        if cell is None:
            return math.inf
        return float(self.dist[cell])


# ----------------------------------------------------------------------------------------------
# The reasoner
# ----------------------------------------------------------------------------------------------


@dataclass
class Decision:
    """The reasoner's answer: the chosen snapshot index and the reasoning sentence."""

    index: int
    reasoning: str
    rule: str


@dataclass
class _Heading:
    """A direction to follow: from a sign (with the row's number range) or from a person's note."""

    origin: tuple[float, float]
    yaw: float
    source: str
    span: tuple[int, int] | None
    what: str

    def progress(self, xy: tuple[float, float]) -> float:
        """Metres along the direction from its origin."""
        return (xy[0] - self.origin[0]) * math.cos(self.yaw) + (xy[1] - self.origin[1]) * math.sin(self.yaw)

    def lateral(self, xy: tuple[float, float]) -> float:
        """Metres off the line through the origin along the direction."""
        return abs(-(xy[0] - self.origin[0]) * math.sin(self.yaw) + (xy[1] - self.origin[1]) * math.cos(self.yaw))


def _bearing(a: tuple[float, float], b: tuple[float, float]) -> float:
    return math.atan2(b[1] - a[1], b[0] - a[0])


def _in_cone(
    origin: tuple[float, float], yaw: float, xy: tuple[float, float], half_angle: float, min_dist: float = 0.3
) -> bool:
    if math.hypot(xy[0] - origin[0], xy[1] - origin[1]) < min_dist:
        return False
    return abs(wrap_angle(_bearing(origin, xy) - yaw)) <= half_angle


def _same_wall(a: Landmark, b: Landmark, max_offset: float = 1.0) -> bool:
    """Whether two doors sit on the same wall: parallel normals and side by side along the wall.

    Doors facing each other across a corridor (odd / even sides) carry interleaved numbers, and a
    "gradient" between them points across the corridor, not along it.
    """
    if a.normal is None or b.normal is None:
        return True
    if abs(wrap_angle(a.normal - b.normal)) > math.radians(30.0):
        return False
    dx, dy = b.xy[0] - a.xy[0], b.xy[1] - a.xy[1]
    return abs(dx * math.cos(a.normal) + dy * math.sin(a.normal)) <= max_offset


def _door_number(lm: Landmark) -> RoomNumber | None:
    label = lm.info.get("label")
    if label in (None, "", -1, -2, "-1", "-2"):
        return None
    return parse_room_number(str(label))


def _read_doors(lms: list[Landmark], series: tuple[str, str] | None) -> list[tuple[Landmark, RoomNumber]]:
    """Visited doors with a readable label (of ``series`` unless it is None), with their labels."""
    out = []
    for lm in lms:
        n = _door_number(lm) if lm.category == DOOR and lm.visited else None
        if n is not None and (series is None or n.series == series):
            out.append((lm, n))
    return out


class SymbolicReasoner:
    """Chooses the next landmark from a snapshot (see the module docstring for the rules).

    Args:
        ask_radius: metres; an unvisited person this close is asked when nothing is known.
        sign_radius: metres; an unvisited sign this close is read when nothing is known.
        sign_cone: half-angle (radians) of the cone around a sign row's direction.
        note_cone: half-angle (radians) of the cone around a note's first direction.
        max_extrapolation: metres; a target predicted farther than this along a corridor's numbering is
            taken as not on that corridor (the rule does not apply).
        min_gradient: numbers per metre below which two doors give no usable pattern.
        max_gradient: numbers per metre above which two doors are not one run of numbers.
        spot_radius: metres; a predicted spot the robot has checked (been near, or mapped) with no
            candidate this close is a failed prediction and is dropped.
        note_spot_radius: the same for the spot a note with distances describes.
        corridor_band: metres off a direction's line that still count as along it (a corridor and
            the doors on its walls, not the rooms behind them).
        recalibrate: metres; with no read door this close the robot reads one to see the numbering.
        read_radius: metres; the farthest door ahead read while reading doors one by one.
        max_step: metres; the farthest step when skipping doors.
        read_step: metres; the farthest step while reading doors and none is in reach.
        same_door: metres; an unvisited door this close to a read one is taken as the same door.
    """

    def __init__(
        self,
        ask_radius: float = 8.0,
        sign_radius: float = 10.0,
        sign_cone: float = math.radians(35.0),
        note_cone: float = math.radians(60.0),
        max_extrapolation: float = 40.0,
        min_gradient: float = 0.05,
        max_gradient: float = 1.5,
        spot_radius: float = 6.0,
        note_spot_radius: float = 12.0,
        corridor_band: float = 3.0,
        recalibrate: float = 12.0,
        read_radius: float = 10.0,
        max_step: float = 12.0,
        read_step: float = 6.0,
        same_door: float = 1.2,
    ) -> None:
        self.ask_radius = ask_radius
        self.sign_radius = sign_radius
        self.sign_cone = sign_cone
        self.note_cone = note_cone
        self.max_extrapolation = max_extrapolation
        self.min_gradient = min_gradient
        self.max_gradient = max_gradient
        self.spot_radius = spot_radius
        self.note_spot_radius = note_spot_radius
        self.corridor_band = corridor_band
        self.recalibrate = recalibrate
        self.read_radius = read_radius
        self.max_step = max_step
        self.read_step = read_step
        self.same_door = same_door
        self._grid: OccupancyGrid | None = None
        self._robot: Pose2D | None = None
        self._target_floor: int | None = None

    def set_context(
        self, grid: OccupancyGrid | None = None, robot: Pose2D | None = None, target_floor: int | None = None
    ) -> None:
        """Give the map (for path distances), the robot pose and/or the known target floor.

        Args:
            grid: the robot's occupancy grid; None to use Euclidean distances.
            robot: robot pose; defaults to ``snapshot.robot``.
            target_floor: the goal's floor when known otherwise (e.g. from a person).
        """
        self._grid = grid
        self._robot = robot
        self._target_floor = target_floor

    # -- helpers -----------------------------------------------------------------------------
    def _distance_fn(self, robot: Pose2D):
        if self._grid is None:
            return lambda xy: math.hypot(xy[0] - robot.x, xy[1] - robot.y)
        paths = PathDistances(self._grid, (robot.x, robot.y))

        def dist(xy: tuple[float, float]) -> float:
            d = paths.to(xy)
            # Unreachable on the current map: rank behind every reachable one, by straight line.
            return d if math.isfinite(d) else 1e6 + math.hypot(xy[0] - robot.x, xy[1] - robot.y)

        return dist

    # -- main --------------------------------------------------------------------------------
    def choose(self, target: str, snapshot: Snapshot) -> Decision:
        """Pick an unvisited landmark index of ``snapshot`` for ``target``.

        Raises:
            ReasonerError: the snapshot has no unvisited landmark.
        """
        lms = snapshot.landmarks
        unvisited = [i for i, lm in enumerate(lms) if not lm.visited]
        # A door seen again from another angle can come back as a second landmark beside the one
        # already read: do not read the same door twice.
        read_doors = [lm.xy for lm, _ in _read_doors(lms, None)]
        again = [
            i for i in unvisited
            if lms[i].category == DOOR and any(math.dist(lms[i].xy, xy) <= self.same_door for xy in read_doors)
        ]
        if len(again) < len(unvisited):
            unvisited = [i for i in unvisited if i not in again]
        if not unvisited:
            raise ReasonerError("no unvisited landmark to choose: every landmark in the snapshot is visited")
        robot = self._robot or snapshot.robot
        dist = self._distance_fn(robot)
        goal = parse_room_number(target)
        name = str(target).strip()

        def nearest(idx: list[int]) -> int:
            return min(idx, key=lambda i: (dist(lms[i].xy), i))

        # Candidates for directed search: doors, frontiers and signs (persons are asked by rule 5).
        movable = [i for i in unvisited if lms[i].category in (DOOR, FRONTIER, SIGN)]
        others = [i for i in unvisited if lms[i].category not in (PERSON, ELEVATOR)]
        base = movable or others or unvisited

        # 0. A staff name with no room yet: the staff directory (a web page) gives the room at once.
        if goal is None:
            lookups = [i for i in unvisited if lms[i].category == DIRECTORY]
            if lookups:
                i = lookups[0]
                return Decision(
                    i,
                    f"I am looking for {name}, a name, not a room; landmark {i} is the staff directory, so I look "
                    f"the name up to learn the room number. Chosen landmark: [{i}]",
                    "directory",
                )

        # 1. Elevator to another floor.
        target_floor = self._target_floor if self._target_floor is not None else (goal.floor if goal else None)
        if target_floor is not None and goal is not None and target_floor != snapshot.floor:
            elevators = [i for i in unvisited if lms[i].category == ELEVATOR]
            if elevators:
                i = nearest(elevators)
                return Decision(
                    i,
                    f"I am looking for {name} on floor {target_floor} but I am on floor {snapshot.floor}; "
                    f"landmark {i} is the nearest unvisited elevator. Chosen landmark: [{i}]",
                    "elevator",
                )
            # 1b. No elevator seen yet (floor cue): the doors here cannot be the goal; find one.
            # (A snapshot's floor 0 is its default: the robot's floor was not given.)
            if snapshot.floor != 0:
                decision = self._find_elevator(name, target_floor, snapshot.floor, lms, unvisited, robot, dist)
                if decision is not None:
                    return decision

        # Prefix / wing cue: unread doors among read doors of another series cannot hold the goal.
        wing = series_evidence(goal, lms)
        kept = [i for i in base if i not in wing.ruled_out]
        left_wing = bool(wing.ruled_out) and bool(kept) and len(kept) < len(base)
        if left_wing:
            base = kept

        reasons: list[str] = []
        if left_wing:
            reasons.append(
                f"the doors read here are numbered {', '.join(wing.other_series)}, another series than {name}, "
                f"so I leave the {len(wing.ruled_out)} unread door(s) among them"
            )
        pool = base
        rule = "nearest"
        heading: _Heading | None = None

        def decide(i: int, rule_name: str) -> Decision:
            text = f"I am looking for {name}. " + "; ".join(reasons) + f". Chosen landmark: [{i}]"
            return Decision(i, text, rule_name)

        # 2. Signs listing the target.
        if goal is not None:
            sign_hit = self._sign_direction(goal, lms, robot)
            # Department cue: no row lists the goal, but the directory named its department.
            dept = goal_department(goal, lms) if sign_hit is None else None
            if dept is not None:
                sign_hit = self._sign_direction(goal, lms, robot, match=lambda t: names_department(t, dept))
                if sign_hit is not None:
                    reasons.append(f"the directory puts {name} in {dept}")
            if sign_hit is not None:
                sign_i, cardinal, text = sign_hit
                origin = lms[sign_i].xy
                yaw = cardinal_to_yaw(cardinal)
                heading = _Heading(origin, yaw, "sign", row_span(text, goal), f"the {cardinal} from sign {sign_i}")
                cone = [i for i in base if _in_cone(origin, yaw, lms[i].xy, self.sign_cone)]
                if not cone:
                    cone = [i for i in base if _in_cone(origin, yaw, lms[i].xy, math.pi / 2 - 1e-6)]
                if cone:
                    pool = cone
                    rule = "sign"
                    reasons.append(f"Sign {sign_i} lists {text} to the {cardinal}")
                else:
                    heading = None
                    reasons.append(f"Sign {sign_i} lists {text} to the {cardinal} but nothing unvisited lies that way")

        def read_nearby_sign(why: str, ahead_of: _Heading | None = None) -> Decision | None:
            signs = [
                i for i in unvisited if lms[i].category == SIGN and robot.distance_to(lms[i].xy) <= self.sign_radius
            ]
            if ahead_of is not None:
                signs = [i for i in signs if ahead_of.progress(lms[i].xy) >= 2.0]
            if not signs:
                return None
            i = nearest(signs)
            return Decision(
                i,
                f"I am looking for {name} and {why}; landmark {i} is an unvisited directions sign nearby, so I "
                f"read it to narrow down the region. Chosen landmark: [{i}]",
                "read_sign",
            )

        # 2b. No sign has told the way yet: read one nearby before following weaker cues (the paper's
        # prompt: "going to directions signs to narrow down regions").
        if rule == "nearest":
            told = goal is not None and heading is not None
            if not told and (goal is not None or not any(lm.category == SIGN and lm.visited for lm in lms)):
                decision = read_nearby_sign("no sign has told me the way yet")
                if decision is not None:
                    return decision
        # 2c. Following a sign: a sign further along (at the next junction) refines the direction.
        elif heading is not None:
            decision = read_nearby_sign(f"I follow {heading.what}", ahead_of=heading)
            if decision is not None:
                return decision

        # 3. Door-number gradient (a prediction already checked on the ground is dropped).
        if goal is not None:
            for (px, py), (a, b), grad in self._gradient_spots(goal, lms, robot):
                ranked = sorted(pool, key=lambda i: (math.hypot(lms[i].xy[0] - px, lms[i].xy[1] - py), i))
                door_or_frontier = [i for i in ranked if lms[i].category in (DOOR, FRONTIER)] or ranked
                if not door_or_frontier:
                    break
                i = door_or_frontier[0]
                gap = math.hypot(lms[i].xy[0] - px, lms[i].xy[1] - py)
                if gap > self.spot_radius and self._checked((px, py), robot):
                    continue
                reasons.append(
                    f"doors {a} and {b} change by {abs(grad):.1f} per metre, so {name} should be near "
                    f"({px:.1f}, {py:.1f}); landmark {i} is the unvisited {lms[i].category} closest to that spot"
                )
                return decide(i, "gradient")

        # 4. People's notes. A note with distances puts the target at a spot (sharpening a sign's
        # direction); a vague note gives a direction only when no sign does ("signs take precedence").
        if rule in ("nearest", "sign"):
            note_hit = self._note_direction(lms)
            if note_hit is not None:
                person_i, legs, note = note_hit
                origin = lms[person_i].xy
                yaw = cardinal_to_yaw(legs[0].cardinal)
                cone = [i for i in pool if _in_cone(origin, yaw, lms[i].xy, self.note_cone)]
                if cone and legs[0].distance is not None:
                    px, py = origin
                    for leg in legs:
                        d = leg.distance if leg.distance is not None else 5.0
                        ly = cardinal_to_yaw(leg.cardinal)
                        px, py = px + d * math.cos(ly), py + d * math.sin(ly)
                    i = min(cone, key=lambda j: (math.hypot(lms[j].xy[0] - px, lms[j].xy[1] - py), j))
                    gap = math.hypot(lms[i].xy[0] - px, lms[i].xy[1] - py)
                    if gap <= self.note_spot_radius or not self._checked((px, py), robot):
                        reasons.append(
                            f"person {person_i} said: {note!r}, which puts the target near ({px:.1f}, {py:.1f}); "
                            f"landmark {i} is the unvisited {lms[i].category} closest to that spot"
                        )
                        return decide(i, "note")
                    reasons.append(f"person {person_i} said: {note!r}, but nothing is left near that spot")
                elif cone and heading is None:
                    heading = _Heading(origin, yaw, "note", None, f"the {legs[0].cardinal} from person {person_i}")
                    if self._follow(heading, cone, lms, robot, goal, dist) is not None:
                        pool = cone
                        rule = "note"
                        reasons.append(f"person {person_i} said: {note!r}, so I go {legs[0].cardinal} from them")
                    else:
                        heading = None
                        reasons.append(f"person {person_i} said: {note!r}, and I have gone as far that way as I can")

        # 4a. No sign or note: the door numbers themselves say which way along the corridor to go
        # ("following ascending/descending door number patterns"), however far the target may be.
        if heading is None and rule == "nearest" and goal is not None:
            heading = self._numbering_heading(goal, lms, robot)
            if heading is not None:
                rule = "numbering"
                reasons.append(f"the door numbers rise towards {name} along {heading.what}")

        # 4b. Follow the direction along the corridor: read a door to see where the numbering is,
        # skip ahead while the numbers are out of the target's range (the paper's "skip doors").
        if heading is not None:
            hit = self._follow(heading, pool, lms, robot, goal, dist)
            if hit is not None:
                i, why = hit
                reasons.append(why)
                return decide(i, rule)

        # 5. Nothing known: ask a person nearby, or read a sign nearby.
        if rule == "nearest":
            people = [
                i for i in unvisited if lms[i].category == PERSON and robot.distance_to(lms[i].xy) <= self.ask_radius
            ]
            if people:
                i = nearest(people)
                return Decision(
                    i,
                    f"I am looking for {name} and know nothing about where it is; landmark {i} is an unvisited "
                    f"person nearby, so I ask for directions. Chosen landmark: [{i}]",
                    "ask",
                )
            decision = read_nearby_sign("know nothing about where it is")
            if decision is not None:
                return decision

        # 6. Nearest in the pool (doors / frontiers first).
        preferred = [i for i in pool if lms[i].category in (DOOR, FRONTIER)] or pool
        i = nearest(preferred)
        what = "nearest unvisited " + lms[i].category
        if rule == "sign":
            tail = f"landmark {i} is the {what} in that direction from the sign"
        elif rule == "note":
            tail = f"landmark {i} is the {what} in that direction from the person"
        else:
            tail = f"nothing points elsewhere, so landmark {i}, the {what}, is next"
        reasons.append(tail)
        return decide(i, rule)

    def _find_elevator(
        self,
        name: str,
        target_floor: int,
        floor: int,
        lms: list[Landmark],
        unvisited: list[int],
        robot: Pose2D,
        dist,
    ) -> Decision | None:
        """The next step towards an elevator not seen yet: a sign's elevator row, a sign, a person, a frontier."""
        head = f"I am looking for {name} on floor {target_floor} but I am on floor {floor} and have seen no elevator"
        hit = elevator_sign(lms)
        if hit is not None:
            sign_i, cardinal = hit
            heading = _Heading(lms[sign_i].xy, cardinal_to_yaw(cardinal), "sign", None, f"sign {sign_i}")
            rp = heading.progress((robot.x, robot.y))
            ahead = [
                i
                for i in unvisited
                if lms[i].category in (FRONTIER, SIGN, DOOR)
                and heading.progress(lms[i].xy) >= max(rp - 2.0, 0.3)
                and heading.lateral(lms[i].xy) <= self.corridor_band
            ]
            if ahead:
                within = [i for i in ahead if robot.distance_to(lms[i].xy) <= self.max_step]
                if within:
                    i = max(within, key=lambda j: (heading.progress(lms[j].xy) - 0.5 * heading.lateral(lms[j].xy), -j))
                else:
                    i = min(ahead, key=lambda j: (heading.progress(lms[j].xy), j))
                return Decision(
                    i,
                    f"{head}; sign {sign_i} points to the elevator to the {cardinal}; landmark {i}, a "
                    f"{lms[i].category}, is the furthest step that way. Chosen landmark: [{i}]",
                    "elevator_sign",
                )
        signs = [i for i in unvisited if lms[i].category == SIGN and robot.distance_to(lms[i].xy) <= self.sign_radius]
        if signs:
            i = min(signs, key=lambda j: (dist(lms[j].xy), j))
            return Decision(
                i, f"{head}; landmark {i} is an unread sign nearby that may point to one. Chosen landmark: [{i}]",
                "read_sign",
            )
        people = [i for i in unvisited if lms[i].category == PERSON and robot.distance_to(lms[i].xy) <= self.ask_radius]
        if people:
            i = min(people, key=lambda j: (dist(lms[j].xy), j))
            return Decision(i, f"{head}; landmark {i} is a person nearby, so I ask. Chosen landmark: [{i}]", "ask")
        frontiers = [i for i in unvisited if lms[i].category == FRONTIER]
        if frontiers:
            i = min(frontiers, key=lambda j: (dist(lms[j].xy), j))
            return Decision(
                i,
                f"{head}; the doors on this floor cannot be the goal, so I explore: landmark {i} is the nearest "
                f"frontier. Chosen landmark: [{i}]",
                "find_elevator",
            )
        return None

    def _checked(self, spot: tuple[float, float], robot: Pose2D) -> bool:
        """Whether a predicted spot has been looked at: the robot is near it or the map knows it."""
        if robot.distance_to(spot) <= self.spot_radius:
            return True
        if self._grid is None:
            return False
        # Seen free space around it (a predicted door spot lies on a wall line, whose cells behind
        # the face stay unknown: the corridor in front of it is what the robot has looked at).
        g = self._grid
        r0, c0 = g.world_to_cell(*spot)
        n = int(math.ceil(1.5 / g.resolution))
        rows, cols = g.shape
        ra, rb, ca, cb = max(0, r0 - n), min(rows, r0 + n + 1), max(0, c0 - n), min(cols, c0 + n + 1)
        if ra >= rb or ca >= cb:
            return False
        return bool(g.free_mask()[ra:rb, ca:cb].any())

    def _follow(
        self,
        heading: _Heading,
        pool: list[int],
        lms: list[Landmark],
        robot: Pose2D,
        goal: RoomNumber | None,
        dist,
    ) -> tuple[int, str] | None:
        """The next door or frontier along a direction, or None when nothing lies ahead in it.

        Candidates are doors and frontiers ahead of the robot within ``corridor_band`` metres of the
        line from the direction's origin. With no door read within ``recalibrate`` metres, or the
        nearest one read inside the target's range, the nearest door ahead is read; otherwise (the
        numbers say the target is further on) the robot skips to the candidate that makes the most
        progress within ``max_step`` metres.
        """
        rp = heading.progress((robot.x, robot.y))
        ahead = [
            i
            for i in pool
            if lms[i].category in (DOOR, FRONTIER)
            and heading.progress(lms[i].xy) >= max(rp - 2.0, 0.3)
            and heading.lateral(lms[i].xy) <= self.corridor_band
        ]
        if not ahead:
            return None
        read = [
            (robot.distance_to(lm.xy), n)
            for lm, n in _read_doors(lms, goal.series if goal is not None else None)
            if robot.distance_to(lm.xy) <= self.recalibrate
        ]
        last = min(read, key=lambda t: t[0])[1] if read else None
        if last is None or goal is None:
            reading = True
            why = f"I follow {heading.what} and read the door numbers here"
        else:
            lo, hi = heading.span if heading.span is not None else (goal.number - 4, goal.number + 4)
            reading = lo <= last.number <= hi
            if reading:
                why = f"I follow {heading.what}; door {last} is within {lo}-{hi}, so I read the doors one by one"
            else:
                why = f"I follow {heading.what}; door {last} is outside {lo}-{hi}, so I skip the doors here"
        if reading:
            doors = [i for i in ahead if lms[i].category == DOOR and robot.distance_to(lms[i].xy) <= self.read_radius]
            if doors:
                i = min(doors, key=lambda j: (dist(lms[j].xy), j))
                return i, why + f"; landmark {i} is the nearest unread door ahead"
        # While reading, short steps (the doors beside the corridor come into view one by one).
        step = self.read_step if reading else self.max_step
        within = [i for i in ahead if robot.distance_to(lms[i].xy) <= step]
        if within:
            i = max(within, key=lambda j: (heading.progress(lms[j].xy) - 0.5 * heading.lateral(lms[j].xy), -j))
        else:
            i = min(ahead, key=lambda j: (heading.progress(lms[j].xy), j))
        return i, why + f"; landmark {i}, a {lms[i].category}, is the furthest step along that way"

    # -- rules -------------------------------------------------------------------------------
    def _sign_direction(
        self, goal: RoomNumber, lms: list[Landmark], robot: Pose2D, match=None
    ) -> tuple[int, str, str] | None:
        """(sign index, cardinal, row text) for the sign to follow now.

        ``match(row_text)`` says whether a row leads to the goal (default: the row lists it).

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
            for cardinal in CARDINALS:
                for text in directions.get(cardinal, []) or []:
                    hit = match(text) if match is not None else text_mentions(text, goal)
                    if found is None and hit:
                        found = (i, cardinal, str(text))
            if found is not None:
                hits.append(found)
        if not hits:
            return None

        def superseded(hit: tuple[int, str, str]) -> bool:
            h = _Heading(lms[hit[0]].xy, cardinal_to_yaw(hit[1]), "sign", None, "")
            for other, _, _ in hits:
                xy = lms[other].xy
                if other != hit[0] and h.progress(xy) > 1.0 and (
                    h.lateral(xy) <= self.corridor_band or _in_cone(h.origin, h.yaw, xy, self.sign_cone)
                ):
                    return True
            return False

        current = [h for h in hits if not superseded(h)] or hits
        return min(current, key=lambda h: (robot.distance_to(lms[h[0]].xy), h[0]))

    def _wall_pair(
        self, anchor: Landmark, an: RoomNumber, group: list[tuple[Landmark, RoomNumber]]
    ) -> tuple[Landmark, RoomNumber, float] | None:
        """The anchor's partner and their gradient (numbers per metre from anchor to partner).

        The partner is the nearest other number of ``group`` on the anchor's wall, 1-25 m away;
        None without one, or when the slope is implausible (doors 3-6 m apart differ by 1-2: a
        "gradient" far off that is two zones, not a pattern).
        """
        partners = [
            d for d in group
            if d[1].number != an.number and 1.0 <= math.dist(d[0].xy, anchor.xy) <= 25.0 and _same_wall(anchor, d[0])
        ]
        if not partners:
            return None
        partner, pn = min(partners, key=lambda d: math.dist(d[0].xy, anchor.xy))
        grad = (pn.number - an.number) / math.dist(partner.xy, anchor.xy)
        if not self.min_gradient <= abs(grad) <= self.max_gradient:
            return None
        return partner, pn, grad

    def _gradient_spots(
        self, goal: RoomNumber, lms: list[Landmark], robot: Pose2D, max_anchors: int = 3
    ) -> list[tuple[tuple[float, float], tuple[str, str], float]]:
        """Predicted target spots from pairs of visited, numbered doors near the robot, best first.

        An anchor is a numbered door near the robot (nearest first), paired by :meth:`_wall_pair`.
        Doors with the target's parity are paired first (odd and even numbers are often on
        opposite sides of a corridor). A pair that puts the target more than
        ``max_extrapolation`` metres away gives no spot.
        """
        doors = _read_doors(lms, goal.series)
        spots: list[tuple[tuple[float, float], tuple[str, str], float]] = []
        seen: set[tuple[str, str]] = set()
        same_parity = [d for d in doors if d[1].number % 2 == goal.number % 2]
        for group in (same_parity, doors):
            if len(group) < 2:
                continue
            for anchor, an in sorted(group, key=lambda d: robot.distance_to(d[0].xy))[:max_anchors]:
                pair = self._wall_pair(anchor, an, group)
                if pair is None:
                    continue
                partner, pn, grad = pair
                key = tuple(sorted((anchor.id, partner.id)))
                if key in seen:
                    continue
                seen.add(key)
                sep = math.dist(partner.xy, anchor.xy)
                ux, uy = (partner.xy[0] - anchor.xy[0]) / sep, (partner.xy[1] - anchor.xy[1]) / sep
                along = (goal.number - an.number) / grad
                if abs(along) > self.max_extrapolation:
                    continue  # the target is not along this corridor's numbering
                spots.append(((anchor.xy[0] + ux * along, anchor.xy[1] + uy * along), (str(an), str(pn)), grad))
        return spots

    def _numbering_heading(self, goal: RoomNumber, lms: list[Landmark], robot: Pose2D) -> _Heading | None:
        """The way along a wall that read door numbers move towards the goal's.

        Taken from the nearest same-wall pair (:meth:`_wall_pair`) of read doors near the robot;
        None without one.
        """
        doors = [d for d in _read_doors(lms, goal.series) if robot.distance_to(d[0].xy) <= 2 * self.recalibrate]
        for anchor, an in sorted(doors, key=lambda d: robot.distance_to(d[0].xy)):
            pair = self._wall_pair(anchor, an, doors)
            if pair is None:
                continue
            partner, pn, grad = pair
            yaw = _bearing(anchor.xy, partner.xy)
            if (goal.number - an.number) / grad < 0:
                yaw = wrap_angle(yaw + math.pi)
            return _Heading(anchor.xy, yaw, "numbering", None, f"the wall from door {an} past door {pn}")
        return None

    def _note_direction(self, lms: list[Landmark]) -> tuple[int, list[NoteLeg], str] | None:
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
