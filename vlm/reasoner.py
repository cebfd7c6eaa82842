"""Symbolic landmark chooser for the offline backend (the job of prompt 1 without a VLM).

It reasons over the same structured snapshot the VLM sees as JSON, plus landmark positions and
the robot's own occupancy map (path distances), in two layers:

**Evidence.** Every registered cue model (:mod:`reasonnav.vlm.cues`: ``sign``, ``department``,
``gradient`` (numbering along a wall), ``series`` (prefix / wing), ``note``, ``floor``,
``directory``, ``visited`` (already looked here), and any a user registers) turns the snapshot into
:class:`reasonnav.vlm.cues.Evidence`, each with a trust weight (a sign outranks a person's note).
Every piece with a field is added to one goal-likelihood map over the robot's map and beyond its
frontiers (:class:`reasonnav.vlm.belief.BeliefMap`), which is drawn into the decision picture;
the decision's reasoning lists the cues that moved it.

**Decision.** The evidence is taken in the order of trust the paper's prompt asks for:

1. **Directory** for a staff-name goal (the room number is one lookup away).
2. **Floor**: an elevator when the goal's floor differs from the current floor; with none seen, an
   unread sign nearby, the latest sign row naming the elevator (forward only), a person nearby,
   else the landmark that tells most per metre among frontiers outside rooms, signs and people
   anywhere (the doors here cannot be the goal).
3. **Series**: unread doors among read doors of another wing's series are left out. Then a
   frontier inside a room whose door has been read (not the goal's number) is left out, unless
   nothing else is left: that room is not the goal.
4. **Signs** ("follow those directions. This will take precedence"): the sign row listing the goal
   (or naming its department) gives a cone, widened near the sign to the doors of the corridor it
   points down (a door just past the sign on the wall across is on the way); until a sign has
   told the way an unread sign nearby is read first; while following one, an unread sign further
   along is read, one the robot has passed included, unless the door numbers' spot (step 5's)
   lies ahead along the way: then a sign over 1 m behind the robot is not turned back for.
   "Nearby" shrinks with every sign read here that showed no text (a poster taken for a sign) and
   grows back with every sign that had text.
   **Across the corridor**: before a wall's numbering (steps 5 and 7) is followed with no sign's
   direction, an unread door close by across the corridor from the read ones is read, when the
   read wall is numbered one by one (consecutive numbers, not odd / even) and no door on the other
   wall has been read nearby: such a wall's numbers say nothing about the other's (a U-shaped run
   comes back along it, or each side is numbered apart).
5. **Door-number spots** ("following ascending/descending door number patterns ... skip doors"):
   the unvisited door or frontier nearest a predicted spot; a spot already looked at with nothing
   left near it is dropped.
6. **People's notes**: a note with distances puts the goal at a spot (it sharpens a sign's
   direction); a vague note gives a direction only when no sign does.
7. **Numbering direction** along a wall when no sign or note gives one.
8. **Following a direction** along the corridor: read a door to see where the numbering is; while
   the numbers are outside the goal's range (the sign row's, or within 4 of the goal, also for a
   row naming the room itself; a row's range longer than 17 numbers only within 8 of the goal),
   skip ahead up to 12 m; inside the range, read the doors one by one. Only the read doors of the
   followed corridor (near the direction's line) say which: a door of the corridor just left does
   not. The steps stay in the corridor: a frontier inside a room (behind a door) is taken only
   when nothing else lies ahead.
9. **Nothing known** (no cue gave a direction or a spot): the landmark with the best expected
   progress per metre on the belief; when the belief is flat, the one whose reading would narrow
   it most per metre: a person (asked even when far: "ask people seen at a distance before
   crawling"), an unread sign, or a long frontier (it rules out the most of the building), before
   the nearest door.

It never chooses a visited landmark, nor a second landmark for a door already read.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from reasonnav.labels import RoomLabel, parse_label, row_covers
from reasonnav.perception.landmarks import (
    DOOR,
    ELEVATOR,
    FRONTIER,
    PERSON,
    SIGN,
    Landmark,
    Snapshot,
)
from reasonnav.types import OccupancyGrid, Pose2D, wrap_angle
from reasonnav.vlm.belief import BeliefMap
from reasonnav.vlm.cues import Cue, CueContext, Evidence, Heading, default_cues, in_cone, read_doors
from reasonnav.vlm.cues.directory import DIRECTORY
from reasonnav.vlm.cues.gradient import same_wall
from reasonnav.vlm.cues.note import NoteLeg, note_is_informative, note_spot, parse_note_legs
from reasonnav.vlm.cues.sign import sign_record, sign_reliability
from reasonnav.vlm.cues.visited import checked, seen_again

__all__ = [
    "DIRECTORY",
    "Decision",
    "ExploreValues",
    "NoteLeg",
    "PathDistances",
    "ReasonerError",
    "RoomNumber",
    "SymbolicReasoner",
    "note_is_informative",
    "parse_note_legs",
    "parse_room_number",
    "text_mentions",
]


class ReasonerError(ValueError):
    """The reasoner cannot choose (no unvisited landmark, or a bad target)."""


# One parser for every label format (``N117``, ``B-219``, ``1-101``, ``3.027``, ``3027A``,
# ``Room 12``): numbers are compared only within one series (prefix, block).
RoomNumber = RoomLabel
parse_room_number = parse_label
text_mentions = row_covers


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


def behind_a_door(xy: tuple[float, float], doors: list[Landmark], depth: float = 0.2, reach: float = 4.0) -> bool:
    """Whether a point lies inside a room: behind a door's plane (away from its face) near it.

    A door's ``normal`` is the way its face points (into the corridor); a point more than ``depth``
    metres behind that plane, within ``reach`` metres of the door and within half ``reach`` of its
    line, is in the room behind it.

    Args:
        xy: the point.
        doors: door landmarks with a normal.
        depth: metres behind the door plane.
        reach: metres from the door.
    """
    for d in doors:
        dx, dy = xy[0] - d.xy[0], xy[1] - d.xy[1]
        if dx * dx + dy * dy > reach * reach:
            continue
        nx, ny = math.cos(d.normal), math.sin(d.normal)
        along = dx * nx + dy * ny
        across = abs(-dx * ny + dy * nx)
        if along < -depth and across <= 0.5 * reach:
            return True
    return False


def _faces(a: Landmark, b: Landmark, reach: float) -> bool:
    """Whether door ``b`` is across the corridor from door ``a``.

    Opposite normals (within 30 degrees), 1-8 m in front of ``a`` and at most ``reach`` metres
    along its wall.
    """
    assert a.normal is not None and b.normal is not None
    if abs(wrap_angle(a.normal - b.normal - math.pi)) > math.radians(30.0):
        return False
    nx, ny = math.cos(a.normal), math.sin(a.normal)
    dx, dy = b.xy[0] - a.xy[0], b.xy[1] - a.xy[1]
    return 1.0 <= dx * nx + dy * ny <= 8.0 and abs(-dx * ny + dy * nx) <= reach


def _furthest_step(heading: Heading, ahead: list[int], lms: list[Landmark], robot: Pose2D, step: float) -> int:
    """Of ``ahead``, the one furthest along ``heading`` within ``step`` metres (off the line counts half).

    With none that close, the nearest along the heading.
    """
    within = [i for i in ahead if robot.distance_to(lms[i].xy) <= step]
    if within:
        return max(within, key=lambda j: (heading.progress(lms[j].xy) - 0.5 * heading.lateral(lms[j].xy), -j))
    return min(ahead, key=lambda j: (heading.progress(lms[j].xy), j))


# ----------------------------------------------------------------------------------------------
# The reasoner
# ----------------------------------------------------------------------------------------------


@dataclass
class ExploreValues:
    """What reaching a landmark is worth when no cue gives a way (step 10), before dividing by metres.

    Attributes:
        sign: an unread sign, times the sign cue's trust.
        person: a person to ask, times the note cue's trust.
        door_uncalibrated: a door with no door of the goal's series read within ``recalibrate``.
        door_second: a door with one such door read nearby on its wall (the pair gives the
            direction); half of it with such doors read nearby only on other walls.
        door_mass: a door with two or more read on its wall nearby (reading it is a crawl): this
            times the belief mass within 2 m of it.
        frontier: a frontier, times the belief mass within ``frontier_radius`` of it over a flat
            belief's (at most 3 times).
        frontier_radius: metres.
        other: any other category.
        progress: weight of the expected progress towards the goal (1 = all the way).
        travel0: metres added to every path distance (the cost of stopping to read or ask).
    """

    sign: float = 1.0
    person: float = 1.0
    door_uncalibrated: float = 0.35
    door_second: float = 0.2
    door_mass: float = 2.0
    frontier: float = 0.12
    frontier_radius: float = 6.0
    other: float = 0.05
    progress: float = 1.0
    travel0: float = 4.0


@dataclass
class Decision:
    """The reasoner's answer.

    Attributes:
        index: the chosen snapshot index.
        reasoning: the reasoning sentence (ends with ``Chosen landmark: [index]``).
        rule: which step of the decision chose (``sign``, ``gradient``, ``nearest`` ...).
        cues: names of the cues whose evidence moved the decision (used by it or moved the belief).
        belief: the goal-likelihood map the evidence built.
    """

    index: int
    reasoning: str
    rule: str
    cues: list[str] = field(default_factory=list)
    belief: BeliefMap | None = None


class SymbolicReasoner:
    """Chooses the next landmark from a snapshot (see the module docstring for the steps).

    Args:
        ask_radius: metres; an unvisited person this close is asked when nothing is known.
        sign_radius: metres; an unvisited sign this close is read when nothing is known (times the
            share of signs read here that had text, :func:`~reasonnav.vlm.cues.sign.sign_reliability`).
        sign_cone: half-angle (radians) of the cone around a sign row's direction.
        note_cone: half-angle (radians) of the cone around a note's first direction.
        max_extrapolation: metres; a target predicted farther than this along a corridor's numbering is
            taken as not on that corridor (the ``gradient`` cue gives no spot).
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
        read_window: numbers either side of the goal read one by one inside a sign row's range that
            is longer than ``2 * read_window + 1`` ("1-109 to 1-170" for 1-170: the doors are skipped
            up to 1-162); a ``max_step`` skip passes about 3-6 numbers, so it cannot pass the goal.
        metres_per_number: metres along a corridor per room number, a low guess (rooms about 6 m
            wide, numbered on both walls): a skip that has come ``gap * metres_per_number`` past the
            last door read, ``gap`` numbers short of the goal's range, reads the doors from there on
            (two skips from one door read would pass the goal).
        same_door: metres; an unvisited door this close to a read one is taken as the same door.
        across_reach: metres; before following the numbering of a wall numbered one by one, an
            unread door across the corridor this close (path) is read first, when no door on its wall
            has been read nearby.
        behind_margin: metres; while following a sign with the door numbers' spot (the one step 5
            takes) more than this far ahead of the robot along its way, an unread sign more than this
            far behind the robot (along the way) is not turned back for.
        cues: the cue models to run; every registered cue (:func:`reasonnav.vlm.cues.default_cues`)
            when None.
        trust: trust overrides by cue name (for the default cues).
        explore_values: what each kind of landmark is worth when no cue gives a way (step 10).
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
        read_window: int = 8,
        metres_per_number: float = 3.0,
        same_door: float = 1.2,
        across_reach: float = 5.0,
        behind_margin: float = 1.0,
        cues: list[Cue] | None = None,
        trust: dict[str, float] | None = None,
        explore_values: ExploreValues | None = None,
    ) -> None:
        self.ask_radius = ask_radius
        self.sign_radius = sign_radius
        self.sign_cone = sign_cone
        self.note_cone = note_cone
        self.spot_radius = spot_radius
        self.note_spot_radius = note_spot_radius
        self.corridor_band = corridor_band
        self.recalibrate = recalibrate
        self.read_radius = read_radius
        self.max_step = max_step
        self.read_step = read_step
        self.read_window = read_window
        self.metres_per_number = metres_per_number
        self.same_door = same_door
        self.across_reach = across_reach
        self.behind_margin = behind_margin
        self.explore_values = explore_values or ExploreValues()
        gradient = {
            "min_gradient": min_gradient,
            "max_gradient": max_gradient,
            "max_extrapolation": max_extrapolation,
            "recalibrate": recalibrate,
        }
        self.cues: list[Cue] = cues if cues is not None else default_cues(trust, {"gradient": gradient})
        self._grid: OccupancyGrid | None = None
        self._robot: Pose2D | None = None
        self._target_floor: int | None = None
        self.last_belief: BeliefMap | None = None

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

    def observe(self, target: str, snapshot: Snapshot) -> tuple[CueContext, list[Evidence], BeliefMap]:
        """Run every cue on the snapshot and build the belief (the decision's first layer).

        Raises:
            ReasonerError: the snapshot has no unvisited landmark.
        """
        lms = snapshot.landmarks
        unvisited = [i for i, lm in enumerate(lms) if not lm.visited]
        # A door seen again from another angle can come back as a second landmark beside the one
        # already read: do not read the same door twice.
        again = seen_again(lms, unvisited, self.same_door)
        if len(again) < len(unvisited):
            unvisited = [i for i in unvisited if i not in again]
        if not unvisited:
            raise ReasonerError("no unvisited landmark to choose: every landmark in the snapshot is visited")
        robot = self._robot or snapshot.robot
        goal = parse_room_number(target)
        target_floor = self._target_floor if self._target_floor is not None else (goal.floor if goal else None)
        ctx = CueContext(
            target=str(target),
            goal=goal,
            lms=lms,
            robot=robot,
            floor=snapshot.floor,
            target_floor=target_floor,
            grid=self._grid,
            dist=self._distance_fn(robot),
            candidates=unvisited,
        )
        evidence = [ev for cue in self.cues for ev in cue.observe(ctx)]
        belief = BeliefMap.for_snapshot(lms, robot, self._grid)
        for ev in evidence:
            belief.add(ev)
        return ctx, evidence, belief

    def _sign_reach(self, lms: list[Landmark]) -> tuple[float, str]:
        """How far the robot turns aside to read an unread sign, and the reasoning's note on it.

        ``sign_radius`` times :func:`~reasonnav.vlm.cues.sign.sign_reliability`: every "sign" read
        here with no text (a poster the detector took for a sign) shortens the detour an unread one
        is worth; every sign read with text lengthens it again.
        """
        real, empty = record = sign_record(lms)
        if not empty:
            return self.sign_radius, ""
        reach = self.sign_radius * sign_reliability(lms, record)
        return reach, (
            f" ({empty} of the {real + empty} signs read here showed no text, so I turn aside for one "
            f"only within {reach:.1f} m)"
        )

    # -- main --------------------------------------------------------------------------------
    def choose(self, target: str, snapshot: Snapshot) -> Decision:
        """Pick an unvisited landmark index of ``snapshot`` for ``target``.

        Raises:
            ReasonerError: the snapshot has no unvisited landmark.
        """
        ctx, evidence, belief = self.observe(target, snapshot)
        used: list[Evidence] = []
        decision = self._decide(ctx, evidence, belief, used)
        names = list(dict.fromkeys([ev.cue for ev in used] + [c.cue for c in belief.moved_by()]))
        decision.cues = names
        decision.belief = belief
        self.last_belief = belief
        tail = f"Chosen landmark: [{decision.index}]"
        if names and decision.reasoning.endswith(tail):
            moved = {c.cue: c.moved for c in belief.moved_by()}
            listed = ", ".join(
                f"{n} (trust {next(c.trust for c in self.cues if c.name == n):.1f}"
                + (f", moved the belief {moved[n]:.2f})" if n in moved else ")")
                for n in names
                if any(c.name == n for c in self.cues)
            )
            if listed:
                decision.reasoning = decision.reasoning[: -len(tail)] + f"Cues: {listed}. " + tail
        return decision

    def _decide(self, ctx: CueContext, evidence: list[Evidence], belief: BeliefMap, used: list[Evidence]) -> Decision:
        """The second layer: take the evidence in the order of trust (module docstring, steps 1-9)."""
        lms, robot, goal, dist = ctx.lms, ctx.robot, ctx.goal, ctx.dist
        unvisited = ctx.candidates
        name = ctx.name

        def first(kind: str) -> Evidence | None:
            return next((ev for ev in evidence if ev.kind == kind), None)

        def nearest(idx: list[int]) -> int:
            return min(idx, key=lambda i: (dist(lms[i].xy), i))

        # Candidates for directed search: doors, frontiers and signs (persons are asked by step 9).
        movable = [i for i in unvisited if lms[i].category in (DOOR, FRONTIER, SIGN)]
        others = [i for i in unvisited if lms[i].category not in (PERSON, ELEVATOR)]
        base = movable or others or unvisited

        # 1. A staff name with no room yet: the staff directory (a web page) gives the room at once.
        ev = first("directory")
        if ev is not None:
            used.append(ev)
            i = ev.landmark
            return Decision(
                i,
                f"I am looking for {name}, a name, not a room; landmark {i} is the staff directory, so I look "
                f"the name up to learn the room number. Chosen landmark: [{i}]",
                "directory",
            )

        # 2. Elevator to another floor.
        ev = first("floor")
        if ev is not None:
            elevators = ev.data["elevators"]
            if elevators:
                used.append(ev)
                i = nearest(elevators)
                return Decision(
                    i,
                    f"I am looking for {name} on floor {ctx.target_floor} but I am on floor {ctx.floor}; "
                    f"landmark {i} is the nearest unvisited elevator. Chosen landmark: [{i}]",
                    "elevator",
                )
            # No elevator seen yet: the doors here cannot be the goal; find one. (A snapshot's
            # floor 0 is its default: the robot's floor was not given.)
            if ctx.floor != 0:
                decision = self._find_elevator(ctx, first("elevator_sign"), used, belief)
                if decision is not None:
                    used.insert(0, ev)
                    return decision

        # 3. Prefix / wing: unread doors among read doors of another series cannot hold the goal.
        reasons: list[str] = []
        wing = first("series")
        if wing is not None:
            kept = [i for i in base if i not in wing.ruled_out]
            if kept and len(kept) < len(base):
                base = kept
                used.append(wing)
                reasons.append(wing.text)
        # A room whose door has been read (it is not the goal) is no way on: a frontier inside it,
        # behind the read door, is left out unless nothing else is left. (A door with the goal's
        # number, 3037 for 3037A, may open onto the goal's suite: its room stays in.)
        read_rooms = [
            lm for lm, n in read_doors(lms)
            if lm.normal is not None and not (goal is not None and n.series == goal.series and n.number == goal.number)
        ]
        if read_rooms:
            outside = [i for i in base if lms[i].category != FRONTIER or not behind_a_door(lms[i].xy, read_rooms)]
            if not outside:
                reasons.append("only frontiers inside rooms whose doors I have read are left, so I look there")
            elif len(outside) < len(base):
                reasons.append(
                    f"{len(base) - len(outside)} frontier(s) inside rooms whose doors I have read are no way on"
                )
                base = outside
        pool = base
        rule = "nearest"
        heading: Heading | None = None

        def decide(i: int, rule_name: str) -> Decision:
            text = f"I am looking for {name}. " + "; ".join(reasons) + f". Chosen landmark: [{i}]"
            return Decision(i, text, rule_name)

        # 4. Signs listing the goal (or naming its department).
        sign = first("sign")
        if sign is not None:
            heading = sign.heading
            origin, yaw = heading.origin, heading.yaw
            # The cone's apex is the sign, but the corridor it points down starts beside it: a door
            # just past the sign on the wall across lies outside the cone and along the way. (Only
            # doors: a frontier there is a side opening, which the sign does not point down.)
            cone = [
                i for i in base
                if in_cone(origin, yaw, lms[i].xy, self.sign_cone)
                or (lms[i].category == DOOR and heading.progress(lms[i].xy) >= 0.5
                    and heading.lateral(lms[i].xy) <= self.corridor_band)
            ]
            if not cone:
                cone = [i for i in base if in_cone(origin, yaw, lms[i].xy, math.pi / 2 - 1e-6)]
            used.append(sign)
            if cone:
                pool = cone
                rule = "sign"
                reasons.append(sign.text)
            else:
                heading = None
                reasons.append(f"{sign.text} but nothing unvisited lies that way")

        reach, posters = self._sign_reach(lms)
        spot_step = self._spot_step(ctx, evidence, pool)

        def read_nearby_sign(why: str, ahead_of: Heading | None = None) -> Decision | None:
            signs = [i for i in unvisited if lms[i].category == SIGN and robot.distance_to(lms[i].xy) <= reach]
            if ahead_of is not None:
                signs = [i for i in signs if ahead_of.progress(lms[i].xy) >= 2.0]
                # A sign the robot has passed may stand at the junction it should have turned at, so
                # it is worth turning back for; but not when the door numbers already put the goal
                # further along the way (a spot ahead): the way is known, the sign is behind.
                rp = ahead_of.progress((robot.x, robot.y))
                spot = spot_step[0].spot if spot_step is not None else None
                if (
                    spot is not None
                    and ahead_of.progress(spot) > rp + self.behind_margin
                    and ahead_of.lateral(spot) <= self.corridor_band
                ):
                    signs = [i for i in signs if ahead_of.progress(lms[i].xy) >= rp - self.behind_margin]
            if not signs:
                return None
            i = nearest(signs)
            return Decision(
                i,
                f"I am looking for {name} and {why}; landmark {i} is an unvisited directions sign nearby{posters}, "
                f"so I read it to narrow down the region. Chosen landmark: [{i}]",
                "read_sign",
            )

        # 4b. No sign has told the way yet: read one nearby before following weaker cues (the paper's
        # prompt: "going to directions signs to narrow down regions").
        if rule == "nearest":
            told = goal is not None and heading is not None
            if not told and (goal is not None or not any(lm.category == SIGN and lm.visited for lm in lms)):
                decision = read_nearby_sign("no sign has told me the way yet")
                if decision is not None:
                    return decision
        # 4c. Following a sign: a sign further along (at the next junction) refines the direction.
        elif heading is not None:
            decision = read_nearby_sign(f"I follow {heading.what}", ahead_of=heading)
            if decision is not None:
                return decision

        # 4d. The numbers of one wall say nothing about the wall across the corridor (a U-shaped run
        # comes back along it; some buildings number each side apart): before following one wall's
        # numbers away, the door across, when close, is read.
        if rule == "nearest" and (first("spot") is not None or first("numbering") is not None):
            across = self._door_across(ctx, pool)
            if across is not None:
                reasons.append(
                    f"the doors read here are on one wall, whose numbers say nothing about the wall across the "
                    f"corridor; landmark {across}, a door across it, is {dist(lms[across].xy):.1f} m away, "
                    "so I read it first"
                )
                return decide(across, "across")

        # 5. Door-number spots (a prediction already checked on the ground is dropped).
        if spot_step is not None:
            ev, i = spot_step
            used.append(ev)
            reasons.append(f"{ev.text}; landmark {i} is the unvisited {lms[i].category} closest to that spot")
            return decide(i, "gradient")

        # 6. People's notes. A note with distances puts the goal at a spot (sharpening a sign's
        # direction); a vague note gives a direction only when no sign does ("signs take precedence").
        note = first("note")
        if rule in ("nearest", "sign") and note is not None:
            legs = note.data["legs"]
            origin, yaw = note.heading.origin, note.heading.yaw
            cone = [i for i in pool if in_cone(origin, yaw, lms[i].xy, self.note_cone)]
            if cone and note.spot is not None:
                used.append(note)
                px, py = note_spot(origin, legs)
                i = min(cone, key=lambda j: (math.hypot(lms[j].xy[0] - px, lms[j].xy[1] - py), j))
                gap = math.hypot(lms[i].xy[0] - px, lms[i].xy[1] - py)
                if gap <= self.note_spot_radius or not checked((px, py), robot, self._grid, self.spot_radius):
                    reasons.append(
                        f"{note.text}, which puts the target near ({px:.1f}, {py:.1f}); "
                        f"landmark {i} is the unvisited {lms[i].category} closest to that spot"
                    )
                    return decide(i, "note")
                reasons.append(f"{note.text}, but nothing is left near that spot")
            elif cone and heading is None:
                used.append(note)
                heading = note.heading
                if self._follow(heading, cone, ctx) is not None:
                    pool = cone
                    rule = "note"
                    reasons.append(f"{note.text}, so I go {legs[0].cardinal} from them")
                else:
                    heading = None
                    reasons.append(f"{note.text}, and I have gone as far that way as I can")

        # 7. No sign or note: the door numbers themselves say which way along the corridor to go
        # ("following ascending/descending door number patterns"), however far the goal may be.
        numbering = first("numbering")
        if heading is None and rule == "nearest" and numbering is not None:
            used.append(numbering)
            heading = numbering.heading
            rule = "numbering"
            reasons.append(numbering.text)

        # 8. Follow the direction along the corridor: read a door to see where the numbering is,
        # skip ahead while the numbers are out of the goal's range (the paper's "skip doors").
        if heading is not None:
            hit = self._follow(heading, pool, ctx)
            if hit is not None:
                i, why = hit
                reasons.append(why)
                return decide(i, rule)

        # 9. Nothing known: ask a person nearby, or read a sign nearby.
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

        # 10. Nothing known, or nothing left along the sign's / note's direction: the belief decides
        # (the best value per metre), not the nearest landmark.
        if rule == "nearest":
            i, why = self._explore(ctx, belief, pool)
            reasons.append(why)
            return decide(i, "explore")
        preferred = [i for i in pool if lms[i].category in (DOOR, FRONTIER)] or pool
        i, why = self._explore(ctx, belief, preferred, ask=False)
        if rule in ("sign", "note"):
            source = "sign" if rule == "sign" else "person"
            reasons.append(f"nothing lies along the corridor that way; in that direction from the {source}, {why}")
        else:  # the numbering's way is used up: anywhere
            reasons.append(f"nothing lies along the corridor that way; {why}")
        return decide(i, rule)

    def _spot_step(self, ctx: CueContext, evidence: list[Evidence], pool: list[int]) -> tuple[Evidence, int] | None:
        """Step 5's choice: the first door-number spot still worth going to, and its landmark.

        The landmark is the unvisited door or frontier of ``pool`` closest to the spot. The spot is
        a door on the anchor's wall, seen from the corridor: a frontier in a room behind a read door
        or behind the spot's own wall is no place to look from, unless nothing else is left. A spot
        the robot has checked on the ground (:func:`~reasonnav.vlm.cues.visited.checked`) with no
        candidate within ``spot_radius`` of it is a failed prediction and is passed over.

        Returns:
            (the spot's evidence, the landmark's index), or None when no spot is left.
        """
        lms, robot = ctx.lms, ctx.robot
        faced = [lm for lm in lms if lm.category == DOOR and lm.normal is not None]
        for ev in (e for e in evidence if e.kind == "spot"):
            px, py = ev.spot
            ranked = sorted(pool, key=lambda i: (math.hypot(lms[i].xy[0] - px, lms[i].xy[1] - py), i))
            door_or_frontier = [i for i in ranked if lms[i].category in (DOOR, FRONTIER)] or ranked
            normal = ev.data.get("normal")
            walls = faced + ([Landmark("spot", DOOR, (px, py, 0.0), normal=normal)] if normal is not None else [])
            door_or_frontier = [
                i for i in door_or_frontier if lms[i].category != FRONTIER or not behind_a_door(lms[i].xy, walls)
            ] or door_or_frontier
            if not door_or_frontier:
                return None
            i = door_or_frontier[0]
            gap = math.hypot(lms[i].xy[0] - px, lms[i].xy[1] - py)
            if gap > self.spot_radius and checked((px, py), robot, self._grid, self.spot_radius):
                continue
            return ev, i
        return None

    def _door_across(self, ctx: CueContext, pool: list[int]) -> int | None:
        """The nearest unread door across the corridor from a wall numbered one by one, or None.

        The wall: read doors of the goal's series within ``recalibrate`` metres of the robot, two of
        them consecutive numbers (differing by 1, at most 10 m apart) on it. Its numbers do not
        interleave with the other side's (as odd / even sides do), so they say nothing about it.
        A candidate is a door of ``pool`` within ``across_reach`` metres (path) of the robot that
        faces such a door (opposite normals, 1-8 m in front of it and at most ``across_reach``
        along its wall), on a wall where no door (of any series) has been read within
        ``recalibrate`` metres of the robot. Doors without a normal are never taken.
        """
        lms, robot, goal, dist = ctx.lms, ctx.robot, ctx.goal, ctx.dist
        if goal is None:
            return None
        near = [
            lm for lm, _ in read_doors(lms) if lm.normal is not None and robot.distance_to(lm.xy) <= self.recalibrate
        ]
        ids = {lm.id for lm in near}
        series = [(lm, n.number) for lm, n in read_doors(lms, goal.series) if lm.id in ids]
        # Only a wall numbered one by one (no interleaving with the wall across, as odd / even sides do).
        walls = [
            a for a, na in series
            if any(abs(na - nb) == 1 and math.dist(a.xy, b.xy) <= 10.0 and same_wall(a, b) for b, nb in series)
        ]
        best: tuple[float, int] | None = None
        for i in pool:
            c = lms[i]
            if c.category != DOOR or c.normal is None or any(same_wall(c, r) for r in near):
                continue
            d = dist(c.xy)
            if d > self.across_reach or not any(_faces(r, c, self.across_reach) for r in walls):
                continue
            if best is None or d < best[0]:
                best = (d, i)
        return best[1] if best is not None else None

    def _explore(self, ctx: CueContext, belief: BeliefMap, pool: list[int], ask: bool = True) -> tuple[int, str]:
        """The landmark with the most expected value per metre of travel when no cue gives a way.

        Value is what reaching the landmark is expected to tell or gain (:class:`ExploreValues`):
        an unread sign or a person (their cue's trust: a reading can narrow the belief to one
        direction), a door where no door of the goal's series has been read nearby (it shows the
        numbering there), a door in a part already read (its share of the belief), a frontier (the
        unknown it opens, weighed by the belief there, so mapped and ruled-out parts count less),
        plus, when the belief is not flat, the expected progress towards the goal it gives. Value is
        divided by the path distance plus ``ExploreValues.travel0`` metres.

        Args:
            ctx: the cue context.
            belief: the decision's belief.
            pool: the candidates (doors, frontiers, signs left after the series cue).
            ask: also consider every unvisited person (when nothing is known).
        """
        lms, goal, dist = ctx.lms, ctx.goal, ctx.dist
        v = self.explore_values
        # People are asked from anywhere when nothing is known (``ask``), not while following a way.
        people = [i for i in ctx.candidates if lms[i].category == PERSON] if ask else []
        cands = list(dict.fromkeys(pool + people))
        trust = {c.name: c.trust for c in self.cues}
        p_sign = sign_reliability(lms)
        read = [lm for lm, _ in read_doors(lms, goal.series if goal is not None else None)]
        p = belief.probability()
        flat = belief.flatness()
        gxs, gys = belief.xs, belief.ys
        d_robot = np.hypot(gxs - ctx.robot.x, gys - ctx.robot.y)
        e_robot = float((p * d_robot).sum())
        # The belief mass a flat belief puts within ``frontier_radius`` of a point (the flat level).
        flat_level = math.pi * v.frontier_radius**2 / (belief.cell**2 * p.size)
        best: tuple[float, int, str] | None = None
        for i in cands:
            lm = lms[i]
            xy = lm.xy
            if lm.category == SIGN:
                gain, what = trust.get("sign", 0.9) * v.sign * p_sign, "an unread sign (it can tell the way)"
            elif lm.category == PERSON:
                gain, what = trust.get("note", 0.5) * v.person, "a person to ask"
            elif lm.category == DOOR:
                near = [r for r in read if math.dist(r.xy, xy) <= self.recalibrate]
                wall = sum(1 for r in near if same_wall(r, lm))
                if not near:
                    gain, what = v.door_uncalibrated, "a door where no number has been read (it shows the numbering)"
                elif wall < 2:
                    gain = v.door_second if wall == 1 else 0.5 * v.door_second
                    what = "a door beside one read (a pair on a wall gives the numbering's direction)"
                else:
                    gain = min(v.door_uncalibrated, v.door_mass * belief.mass_near(xy, 2.0))
                    what = "a door in a part already read"
            elif lm.category == FRONTIER:
                m = belief.mass_near(xy, v.frontier_radius) / max(flat_level, 1e-9)
                gain, what = v.frontier * min(m, 3.0), "a frontier (unknown space beyond it)"
            else:
                gain, what = v.other, f"a {lm.category}"
            progress = 0.0
            if flat < 1.0:
                e_i = float((p * np.hypot(gxs - xy[0], gys - xy[1])).sum())
                progress = (1.0 - flat) * max(0.0, e_robot - e_i) / max(e_robot, 1.0)
            d = dist(xy)
            score = (gain + v.progress * progress) / (d + v.travel0)
            if best is None or score > best[0] + 1e-12:
                best = (score, i, what)
        assert best is not None  # pool is never empty
        score, i, what = best
        if belief.is_flat():
            head = "no cue says where the goal is, so I take the landmark that tells most per metre"
        else:
            px, py = belief.peak()
            head = (
                f"the belief leans towards ({px:.1f}, {py:.1f}), so I take the landmark with the best "
                "expected progress per metre"
            )
        return i, f"{head}: landmark {i}, {what}, {dist(lms[i].xy):.1f} m away"

    def _find_elevator(
        self, ctx: CueContext, sign: Evidence | None, used: list[Evidence], belief: BeliefMap
    ) -> Decision | None:
        """The next step towards an elevator not seen yet (the doors here cannot be the goal).

        In order: an unread sign within ``sign_radius`` (ahead, while following a row), since its
        elevator row may point the way; the furthest step along the latest sign's elevator row
        (only forward: never back along the corridor door by door); a person within
        ``ask_radius``; else the landmark that tells most per metre (:meth:`_explore` over
        frontiers, unread signs and people anywhere: a sign or a person seen at a distance, or the
        frontier opening the most of the unknown, before the nearest frontier).
        """
        lms, robot, dist, unvisited = ctx.lms, ctx.robot, ctx.dist, ctx.candidates
        head = (
            f"I am looking for {ctx.name} on floor {ctx.target_floor} but I am on floor {ctx.floor} and have seen "
            "no elevator"
        )
        heading = sign.heading if sign is not None else None
        rp = heading.progress((robot.x, robot.y)) if heading is not None else 0.0
        reach, posters = self._sign_reach(lms)
        signs = [
            i for i in unvisited
            if lms[i].category == SIGN and robot.distance_to(lms[i].xy) <= reach
            and (heading is None or heading.progress(lms[i].xy) >= rp - 2.0)
        ]
        if signs:
            i = min(signs, key=lambda j: (dist(lms[j].xy), j))
            if sign is not None:
                used.append(sign)
            return Decision(
                i,
                f"{head}; landmark {i} is an unread sign nearby{posters} that may point to one. "
                f"Chosen landmark: [{i}]",
                "read_sign",
            )
        if sign is not None and heading is not None:
            ahead = [
                i
                for i in unvisited
                if lms[i].category in (FRONTIER, SIGN, DOOR)
                and heading.progress(lms[i].xy) >= max(rp + 1.0, 0.3)
                and heading.lateral(lms[i].xy) <= self.corridor_band
            ]
            if ahead:
                used.append(sign)
                i = _furthest_step(heading, ahead, lms, robot, self.max_step)
                return Decision(
                    i,
                    f"{head}; {sign.text}; landmark {i}, a {lms[i].category}, is the furthest step that way. "
                    f"Chosen landmark: [{i}]",
                    "elevator_sign",
                )
        people = [i for i in unvisited if lms[i].category == PERSON and robot.distance_to(lms[i].xy) <= self.ask_radius]
        if people:
            i = min(people, key=lambda j: (dist(lms[j].xy), j))
            return Decision(i, f"{head}; landmark {i} is a person nearby, so I ask. Chosen landmark: [{i}]", "ask")
        pool = [i for i in unvisited if lms[i].category in (FRONTIER, SIGN)]
        if not pool and not any(lms[i].category == PERSON for i in unvisited):
            return None
        # A frontier inside a room (behind one of its doors) is a dead end: elevators are off a
        # corridor or a lobby. Such frontiers are explored only when nothing else is left.
        doors = [lm for lm in lms if lm.category == DOOR and lm.normal is not None]
        outside = [i for i in pool if lms[i].category != FRONTIER or not behind_a_door(lms[i].xy, doors)]
        if outside:
            pool = outside
        i, why = self._explore(ctx, belief, pool, ask=True)
        return Decision(
            i,
            f"{head}; the doors on this floor cannot be the goal, so I look for the way to one: {why}. "
            f"Chosen landmark: [{i}]",
            "find_elevator",
        )

    def _follow(self, heading: Heading, pool: list[int], ctx: CueContext) -> tuple[int, str] | None:
        """The next door or frontier along a direction, or None when nothing lies ahead in it.

        Candidates are doors and frontiers ahead of the robot within ``corridor_band`` metres of the
        line from the direction's origin. With no door of that corridor (within ``corridor_band``
        of the line) read within ``recalibrate`` metres, or the nearest one read inside the goal's
        range, the nearest door ahead is read; otherwise (the numbers say the goal is further on)
        the robot skips to the candidate that makes the most progress within ``max_step`` metres,
        until it has come as far past that door as the numbers to the range take at
        ``metres_per_number`` (then it reads the doors from there on; for a sign's or the
        numbering's direction only, which say the numbers run towards the goal's along it).
        """
        lms, robot, goal, dist = ctx.lms, ctx.robot, ctx.goal, ctx.dist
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
        # Following a corridor stays in it: a frontier inside a room (behind a door) is no step
        # along the way, unless nothing else lies ahead.
        doors = [lm for lm in lms if lm.category == DOOR and lm.normal is not None]
        corridor = [i for i in ahead if lms[i].category != FRONTIER or not behind_a_door(lms[i].xy, doors)]
        ahead = corridor or ahead
        # Where the robot is in the numbering is told by the doors of the corridor it follows, not by
        # those of the corridor it has just left (a door of the spine says nothing about the wing).
        read = [
            (robot.distance_to(lm.xy), n, lm)
            for lm, n in read_doors(lms, goal.series if goal is not None else None)
            if robot.distance_to(lm.xy) <= self.recalibrate and heading.lateral(lm.xy) <= self.corridor_band
        ]
        _, last, last_lm = min(read, key=lambda t: t[0]) if read else (None, None, None)
        if last is None or goal is None:
            reading = True
            why = f"I follow {heading.what} and read the door numbers here"
        else:
            lo, hi = heading.span if heading.span is not None else (goal.number - 4, goal.number + 4)
            if hi - lo < 8:  # a row naming the room itself ("A-320 Reception"): read within 4 of it
                lo, hi = min(lo, goal.number - 4), max(hi, goal.number + 4)
            w = self.read_window
            if hi - lo > 2 * w and lo <= goal.number <= hi:  # a long range: read only near the goal
                lo, hi = max(lo, goal.number - w), min(hi, goal.number + w)
            reading = lo <= last.number <= hi
            gap = lo - last.number if last.number < lo else last.number - hi
            come = max(0.0, rp - heading.progress(last_lm.xy))
            if reading:
                why = f"I follow {heading.what}; door {last} is within {lo}-{hi}, so I read the doors one by one"
            elif heading.source in ("sign", "numbering") and come >= gap * self.metres_per_number:
                # Only a sign's row or the numbering itself says the numbers run towards the goal's
                # along the way; a person's "go West, then North" does not.
                reading = True
                why = (
                    f"I follow {heading.what}; door {last} is {gap} number(s) short of {lo}-{hi} and I have come "
                    f"{come:.0f} m past it (at {self.metres_per_number:g} m a number), so I read the doors from here"
                )
            else:
                why = f"I follow {heading.what}; door {last} is outside {lo}-{hi}, so I skip the doors here"
        if reading:
            doors = [i for i in ahead if lms[i].category == DOOR and robot.distance_to(lms[i].xy) <= self.read_radius]
            if doors:
                i = min(doors, key=lambda j: (dist(lms[j].xy), j))
                return i, why + f"; landmark {i} is the nearest unread door ahead"
        # While reading, short steps (the doors beside the corridor come into view one by one).
        step = self.read_step if reading else self.max_step
        i = _furthest_step(heading, ahead, lms, robot, step)
        return i, why + f"; landmark {i}, a {lms[i].category}, is the furthest step along that way"
