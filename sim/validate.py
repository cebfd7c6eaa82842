"""Authoring checks for floor plans and task suites: every problem with its element and a fix.

``reasonnav world validate FILE`` and ``reasonnav suite validate FILE`` print what these functions
find. A floor plan is checked in two stages:

1. loading (:func:`reasonnav.sim.floorplan.load_floorplan`): syntax, schema, limits and the
   consistency rules of :func:`reasonnav.sim.floorplan.validate_plan` (overlaps, doors that reach
   a corridor, free-space positions, unique ids, ...). These are errors; the later checks run once
   they are fixed.
2. the checks here, on a plan that loads:

   - ``walls``: a room is separated from every corridor, room and elevator car it faces by a wall
     at least ``wall_thickness`` thick (a room flush with a corridor is an open alcove);
   - ``clearance``: the start pose clears walls by the robot's radius and people by both radii;
     people do not overlap each other or stand in a doorway;
   - ``connectivity``: every room can be reached from the start by a robot of the simulator's
     size (corridors, doors, elevator rides), and every floor is reached by some elevator;
   - ``sign arrows``: each sign row's arrow points along the shortest route to the rooms it names
     (:func:`reasonnav.sim.generator.sign_direction_problems`);
   - ``agent`` warnings, for what the agent cannot use or may misread: a room number whose
     leading digits name another floor (the agent infers the floor from them), a sign row that
     names no room number or range, a room without a label plate (the agent can never confirm it).

``--strict`` treats warnings as errors. A suite (:func:`check_suite`) is checked task by task:
world (all of the above), start pose, goal present and reachable, time limit.
"""

from __future__ import annotations

import math
import re
import sys
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Literal, TextIO

import numpy as np

from reasonnav.sim.floorplan import (
    FloorPlan,
    FloorPlanError,
    PlanIssue,
    Rect,
    Start,
    arrow_yaw,
    floor_free_rects,
    in_free_space,
    load_floorplan,
    rooms_in_text,
)

if TYPE_CHECKING:
    from reasonnav.evaluation import Suite

Severity = Literal["error", "warning"]

ROBOT_RADIUS = 0.3
"""Metres: the simulated robot's body radius (``SimRobotConfig.radius``)."""
PERSON_RADIUS = 0.22
"""Metres: a simulated person's collision radius (``reasonnav.sim.world.NPC_RADIUS``)."""
ROBOT_TOP_SPEED = 0.7
"""Metres per second: the simulated base's speed limit (``SimRobotConfig.max_speed``)."""
REACH_RESOLUTION = 0.1
"""Metres per cell of the reachability raster."""

_COMPASS_OF_YAW = {0: "east", 90: "north", 180: "west", -180: "west", -90: "south"}


@dataclass(frozen=True)
class Finding:
    """One problem found by a check.

    Attributes:
        severity: ``error`` (the world or task is wrong) or ``warning`` (it runs, but the agent
            cannot use something or may misread it).
        check: which check found it (``load``, ``walls``, ``clearance``, ``connectivity``,
            ``sign arrows``, ``agent``, ``task``).
        element: the element, as in loading errors: ``floors[0] (floor 3).rooms[4] (room 3005)``.
        problem: what is wrong, in words.
        fix: a suggested fix.
    """

    severity: Severity
    check: str
    element: str
    problem: str
    fix: str = ""

    def line(self, strict: bool = False) -> str:
        """One printable line: ``ERROR   [walls] element: problem (fix: ...)``."""
        sev = "error" if strict else self.severity
        text = f"{sev.upper():7s} [{self.check}] {self.element}: {self.problem}"
        return text + (f" (fix: {self.fix})" if self.fix else "")


@dataclass
class WorldReport:
    """What :func:`validate_world` found.

    Attributes:
        source: the world as given.
        plan: the loaded plan, or None when it does not load.
        findings: every problem, errors first.
    """

    source: str
    plan: FloorPlan | None
    findings: list[Finding] = field(default_factory=list)

    def errors(self, strict: bool = False) -> list[Finding]:
        """The findings that count as errors (all of them with ``strict``)."""
        return [f for f in self.findings if strict or f.severity == "error"]

    def warnings(self) -> list[Finding]:
        """The warnings."""
        return [f for f in self.findings if f.severity == "warning"]


# ----------------------------------------------------------------------------------------------
# Fixes for loading problems
# ----------------------------------------------------------------------------------------------

_LOAD_FIXES: tuple[tuple[str, str], ...] = (
    ("unknown key", "remove the key or correct its spelling (docs/floorplan.md lists every field)"),
    ("required field is missing", "add the field"),
    ("overlaps", "move or shrink one of the two rectangles; leave one wall thickness between a room and "
                 "what it faces"),
    ("is on no wall shared with a corridor", "put the door on the wall that faces a corridor, with the room "
                                             "exactly wall_thickness from the corridor's edge"),
    ("does not open onto a corridor", "put the car's door on the wall that faces a corridor on every floor it serves"),
    ("does not fit within", "reduce the door's width or move its offset inside the wall"),
    ("not joined to the rest", "extend the corridor until it overlaps the network (or shares >= 0.6 m of edge)"),
    ("duplicate", "give each one its own value"),
    ("would start inside", "move the start (or the person) further apart, into open corridor"),
    ("closer than", "move it further from the wall"),
    ("not inside a corridor or room", "move it inside a corridor or room"),
    ("not in free space", "move it inside a corridor or room"),
    ("points into a wall", "turn the plate's facing toward the corridor (the way a reader looks from)"),
    ("unknown room", "name a room number that exists in the plan"),
    ("does not exist", "use an existing floor level"),
    ("x_min must be", "write the rectangle as [x_min, y_min, x_max, y_max]"),
    ("y_min must be", "write the rectangle as [x_min, y_min, x_max, y_max]"),
    ("invalid YAML", "fix the YAML syntax at the line given"),
    ("invalid JSON", "fix the JSON syntax at the line given"),
    ("no such floor-plan file", "check the path, or use a built-in world name (reasonnav world list)"),
    ("not a floor-plan file", "check the path, or use a built-in world name (reasonnav world list)"),
)


def _load_fix(problem: str) -> str:
    for needle, fix in _LOAD_FIXES:
        if needle in problem:
            return fix
    return "see docs/floorplan.md for the field's rules"


def _load_findings(issues: Iterable[PlanIssue]) -> list[Finding]:
    out = []
    for i in issues:
        element = f"{i.element}.{i.field}" if i.field else i.element
        out.append(Finding("error", "load", element, i.problem, _load_fix(i.problem)))
    return out


# ----------------------------------------------------------------------------------------------
# Checks on a plan that loads
# ----------------------------------------------------------------------------------------------


def _floor_name(fi: int, level: int) -> str:
    return f"floors[{fi}] (floor {level})"


def _rect_gap(a: Rect, b: Rect) -> tuple[str, float, float] | None:
    """How ``a`` faces ``b``: (side of ``a``, gap in metres, length of the shared span), or None.

    Two rectangles face each other when their projections overlap on one axis by more than a
    few centimetres; the gap is then the distance between them along the other axis.
    """
    ox = min(a[2], b[2]) - max(a[0], b[0])
    oy = min(a[3], b[3]) - max(a[1], b[1])
    if ox > 0.05 and oy <= 1e-9:  # one above the other
        return ("north", b[1] - a[3], ox) if b[1] >= a[3] - 1e-9 else ("south", a[1] - b[3], ox)
    if oy > 0.05 and ox <= 1e-9:
        return ("east", b[0] - a[2], oy) if b[0] >= a[2] - 1e-9 else ("west", a[0] - b[2], oy)
    return None


def check_walls(plan: FloorPlan) -> list[Finding]:
    """Every room is walled off (``wall_thickness``) from what it faces: corridors, rooms, cars."""
    t = plan.wall_thickness
    out: list[Finding] = []
    for fi, floor in enumerate(plan.floors):
        fel = _floor_name(fi, floor.level)
        others: list[tuple[str, Rect]] = [
            (f"{fel}.corridors[{ci}] (corridor {c.id})", c.rect) for ci, c in enumerate(floor.corridors)
        ]
        others += [(f"elevators[{ei}] (elevator {e.id})", e.rect) for ei, e in enumerate(plan.elevators)
                   if floor.level in e.floors]
        rooms = [(f"{fel}.rooms[{ri}] (room {r.number})", r.rect) for ri, r in enumerate(floor.rooms)]
        for ri, (rel, rect) in enumerate(rooms):
            # Each pair of rooms once; corridors and cars against every room.
            for oel, orect in others + rooms[ri + 1 :]:
                faced = _rect_gap(rect, orect)
                if faced is None:
                    continue
                side, gap, span = faced
                if gap < t - 1e-6:
                    edge = {"north": rect[3], "south": rect[1], "east": rect[2], "west": rect[0]}[side]
                    target = {"north": orect[1] - t, "south": orect[3] + t, "east": orect[0] - t,
                              "west": orect[2] + t}[side]
                    axis = "y_max" if side == "north" else "y_min" if side == "south" else \
                        "x_max" if side == "east" else "x_min"
                    what = "no wall" if gap <= 1e-6 else f"a wall only {gap:.2f} m thick"
                    out.append(Finding(
                        "error", "walls", rel,
                        f"{what} between its {side} edge ({edge:g}) and {oel} over {span:.2f} m; the plan's walls are "
                        f"{t:g} m (the room is an open alcove, lidar and camera see through)",
                        f"set the room's {axis} to {target:g} (wall_thickness {t:g} m from the other's edge)",
                    ))
    return out


def check_clearance(plan: FloorPlan, start: Start | None = None, element: str = "start") -> list[Finding]:
    """The start clears walls (robot radius) and people; people clear each other and doorways."""
    from reasonnav.sim.layout import door_gap

    out: list[Finding] = []
    s = start or plan.start
    levels = [f.level for f in plan.floors]
    if s.floor not in levels:
        return [Finding("error", "clearance", element, f"floor {s.floor} does not exist (floors: {levels})",
                        "use an existing floor level")]
    fi = levels.index(s.floor)
    floor = plan.floors[fi]
    free = floor_free_rects(plan, floor)
    if not in_free_space(free, s.x, s.y):
        out.append(Finding("error", "clearance", element, f"({s.x:g}, {s.y:g}) on floor {s.floor} is not in a "
                           "corridor or room", "move the start inside a corridor"))
    elif not in_free_space(free, s.x, s.y, ROBOT_RADIUS):
        out.append(Finding("error", "clearance", element,
                           f"({s.x:g}, {s.y:g}) is closer than the robot's radius ({ROBOT_RADIUS} m) to a wall: "
                           "the robot would start inside it", f"move the start at least {ROBOT_RADIUS + 0.1:g} m "
                           "from every wall (the middle of a corridor)"))
    for ni, n in enumerate(floor.npcs):
        d = math.hypot(n.pos[0] - s.x, n.pos[1] - s.y)
        if d < ROBOT_RADIUS + PERSON_RADIUS + 0.05:
            out.append(Finding("error", "clearance", element,
                               f"({s.x:g}, {s.y:g}) is {d:.2f} m from {_floor_name(fi, floor.level)}.npcs[{ni}] "
                               f"(npc {n.id}): the robot would start inside the person",
                               f"move the start or the person at least {ROBOT_RADIUS + PERSON_RADIUS + 0.3:.1f} m "
                               "apart"))
    if start is not None:
        return out
    for fi, floor in enumerate(plan.floors):
        fel = _floor_name(fi, floor.level)
        gaps = [(f"room {r.number}", door_gap(r.rect, r.door, plan.wall_thickness)) for r in floor.rooms]
        gaps += [(f"elevator {e.id}", door_gap(e.rect, e.door, plan.wall_thickness)) for e in plan.elevators
                 if floor.level in e.floors]
        for ni, n in enumerate(floor.npcs):
            nel = f"{fel}.npcs[{ni}] (npc {n.id})"
            for nj in range(ni):
                m = floor.npcs[nj]
                d = math.hypot(n.pos[0] - m.pos[0], n.pos[1] - m.pos[1])
                if d < 2 * PERSON_RADIUS:
                    out.append(Finding("error", "clearance", nel, f"overlaps npcs[{nj}] (npc {m.id}) ({d:.2f} m "
                                       "apart)", f"move them at least {2 * PERSON_RADIUS + 0.1:.1f} m apart"))
            for what, g in gaps:
                cx, cy = (g[0] + g[2]) / 2, (g[1] + g[3]) / 2
                if math.hypot(n.pos[0] - cx, n.pos[1] - cy) < PERSON_RADIUS + max(g[2] - g[0], g[3] - g[1]) / 2:
                    out.append(Finding("warning", "clearance", nel, f"stands in the doorway of {what}: the robot "
                                       "cannot pass until the person leaves", "move the person into the corridor, "
                                       "beside the door"))
    return out


@dataclass
class _Reach:
    """Per-floor labelled free space (eroded by the robot's radius) and the reachable components."""

    labels: dict[int, np.ndarray]
    origin: dict[int, tuple[float, float]]
    reached: set[tuple[int, int]]
    start_ok: bool

    def component(self, level: int, x: float, y: float) -> int:
        lab = self.labels[level]
        ox, oy = self.origin[level]
        c, r = int((x - ox) / REACH_RESOLUTION), int((y - oy) / REACH_RESOLUTION)
        if not (0 <= r < lab.shape[0] and 0 <= c < lab.shape[1]):
            return 0
        # The nearest labelled cell within 0.4 m (a point may sit in the eroded margin).
        win = 4
        patch = lab[max(0, r - win) : r + win + 1, max(0, c - win) : c + win + 1]
        if lab[r, c]:
            return int(lab[r, c])
        rr, cc = np.nonzero(patch)
        if not len(rr):
            return 0
        k = int(np.argmin((rr - min(r, win)) ** 2 + (cc - min(c, win)) ** 2))
        return int(patch[rr[k], cc[k]])

    def reaches(self, level: int, x: float, y: float) -> bool:
        comp = self.component(level, x, y)
        return comp > 0 and (level, comp) in self.reached


def reachability(plan: FloorPlan, start: Start | None = None) -> _Reach:
    """Which parts of the building a robot of radius :data:`ROBOT_RADIUS` reaches from ``start``.

    Free space (doors open, elevator cars included) is rasterised at :data:`REACH_RESOLUTION`,
    eroded by the robot's radius and split into connected components; an elevator car joins the
    components it stands in on each floor it serves.
    """
    from scipy import ndimage

    from reasonnav.sim.layout import free_space

    s = start or plan.start
    rad = (ROBOT_RADIUS - 0.03) / REACH_RESOLUTION  # a little slack for the raster's rounding
    k = int(math.ceil(rad))
    yy, xx = np.mgrid[-k : k + 1, -k : k + 1]
    disk = (xx**2 + yy**2) <= rad**2
    labels: dict[int, np.ndarray] = {}
    origin: dict[int, tuple[float, float]] = {}
    for f in plan.floors:
        mask, org = free_space(plan, f.level, resolution=REACH_RESOLUTION)
        eroded = ndimage.binary_erosion(mask, structure=disk, border_value=0)
        labels[f.level], _ = ndimage.label(eroded)
        origin[f.level] = org
    reach = _Reach(labels, origin, set(), False)
    levels = {f.level for f in plan.floors}
    if s.floor not in levels:
        return reach
    first = reach.component(s.floor, s.x, s.y)
    if not first:
        return reach
    reach.start_ok = True
    stack = [(s.floor, first)]
    reach.reached.add(stack[0])
    cars = []
    for e in plan.elevators:
        cx, cy = (e.rect[0] + e.rect[2]) / 2, (e.rect[1] + e.rect[3]) / 2
        cars.append([(lvl, reach.component(lvl, cx, cy)) for lvl in e.floors if lvl in levels])
    while stack:
        node = stack.pop()
        for car in cars:
            if node in car:
                for other in car:
                    if other[1] and other not in reach.reached:
                        reach.reached.add(other)
                        stack.append(other)
    return reach


def _room_inside(plan: FloorPlan, room: object) -> tuple[float, float]:
    """A point 0.5 m inside a room, behind the middle of its door."""
    from reasonnav.sim.layout import room_door_outside

    x, y, yaw = room_door_outside(room, plan.wall_thickness)  # type: ignore[arg-type]
    back = plan.wall_thickness + 0.5
    return x - back * math.cos(yaw), y - back * math.sin(yaw)


def check_connectivity(plan: FloorPlan) -> list[Finding]:
    """Every floor is served by an elevator (when there are several) and every room is reachable."""
    out: list[Finding] = []
    if len(plan.floors) > 1:
        served = {lvl for e in plan.elevators for lvl in e.floors}
        for fi, f in enumerate(plan.floors):
            if f.level not in served:
                out.append(Finding("error", "connectivity", _floor_name(fi, f.level),
                                   "no elevator serves this floor: its rooms cannot be reached from other floors",
                                   f"add {f.level} to an elevator's floors"))
    reach = reachability(plan)
    if not reach.start_ok:
        return out  # the start's own problem is reported by check_clearance
    for fi, f in enumerate(plan.floors):
        for ri, r in enumerate(f.rooms):
            x, y = _room_inside(plan, r)
            if not reach.reaches(f.level, x, y):
                why = ("its floor is not reached by any elevator ride from the start floor"
                       if not any(lv == f.level for lv, _ in reach.reached)
                       else f"no path {2 * ROBOT_RADIUS:g} m wide leads from the start to its door")
                out.append(Finding("error", "connectivity", f"{_floor_name(fi, f.level)}.rooms[{ri}] (room {r.number})",
                                   f"the robot cannot reach this room: {why}",
                                   f"make the door and the corridors to it at least {2 * ROBOT_RADIUS + 0.2:.1f} m "
                                   "wide, or join its floor by an elevator"))
    return out


_SIGN_LINE = re.compile(r"^(?P<sign>.+?) row (?P<text>'.*'|\".*\"): (?P<rest>.*)$")
_GOING = re.compile(r"reached going (?P<best>\w+), not (?P<arrow>\w+)")


def compass_of(facing: float, arrow: str) -> str:
    """The compass word of a sign arrow on a sign facing ``facing`` degrees ("" when not axis-aligned)."""
    yaw = arrow_yaw(facing, arrow)  # type: ignore[arg-type]
    r = round(yaw)
    return _COMPASS_OF_YAW.get(r, "") if abs(yaw - r) < 1e-6 and r % 90 == 0 else ""


def check_sign_arrows(plan: FloorPlan) -> list[Finding]:
    """Each sign row's arrow against the shortest route to the rooms it names (by route, not by eye)."""
    from reasonnav.sim.generator import sign_direction_problems

    where: dict[str, tuple[str, float]] = {}
    for fi, f in enumerate(plan.floors):
        for si, s in enumerate(f.signs):
            where[s.id] = (f"{_floor_name(fi, f.level)}.signs[{si}] (sign {s.id})", s.facing)
    # One finding per (sign, row, wrong arrow): the rooms it names are listed together.
    grouped: dict[tuple[str, str, str], list[str]] = {}
    out: list[Finding] = []
    for line in sign_direction_problems(plan):
        m = _SIGN_LINE.match(line)
        if not m or m.group("sign") not in where:
            out.append(Finding("error", "sign arrows", "signs", line, "check the arrow against the corridors"))
            continue
        rest = m.group("rest")
        g = _GOING.search(rest)
        room = re.match(r"room (\S+)", rest)
        if g and room:
            grouped.setdefault((m.group("sign"), m.group("text"), g.group("best")), []).append(room.group(1))
            continue
        element = f"{where[m.group('sign')][0]}.row {m.group('text')}"
        fix = ("choose the arrow that points along the corridor" if "into a wall" in rest
               else "add an elevator to that floor or take the room off the row")
        out.append(Finding("error", "sign arrows", element, rest, fix))
    for (sign, text, best), rooms in grouped.items():
        element, facing = where[sign]
        compass = compass_of(facing, best)
        arrow = next((r.arrow for f in plan.floors for s in f.signs if s.id == sign for r in s.rows
                      if repr(r.text) == text or f'"{r.text}"' == text), "?")
        shown = ", ".join(rooms[:6]) + (f" and {len(rooms) - 6} more" if len(rooms) > 6 else "")
        out.append(Finding("error", "sign arrows", f"{element}.row {text}",
                           f"arrow {arrow} is wrong: the shortest route to room(s) {shown} starts {best}",
                           f"set this row's arrow to {best}" + (f" (or write the row under {compass}:)" if compass
                                                                else "")))
    return out


def check_agent_use(plan: FloorPlan) -> list[Finding]:
    """Warnings for what the agent cannot use or may misread (it reads plates and signs only)."""
    from reasonnav.behaviors.update_goal import floor_of_room

    out: list[Finding] = []
    numbers = [r.number for f in plan.floors for r in f.rooms]
    several = len(plan.floors) > 1
    for fi, f in enumerate(plan.floors):
        fel = _floor_name(fi, f.level)
        for ri, r in enumerate(f.rooms):
            rel = f"{fel}.rooms[{ri}] (room {r.number})"
            guess = floor_of_room(r.number)
            if guess is not None and guess != f.level:
                out.append(Finding("warning", "agent", rel,
                                   f"its leading digits say floor {guess} but it is on floor {f.level}: the agent "
                                   f"infers a goal's floor from them and would ride to floor {guess}",
                                   f"number the room {f.level}xx(x) like the rest of the floor, or move it to floor "
                                   f"{guess}"))
            elif guess is None and several:
                out.append(Finding("warning", "agent", rel,
                                   "the number has no floor digits (fewer than 3 digits): the agent cannot tell "
                                   "which floor it is on", f"number it {f.level}01-style"))
            if not r.label_text.strip():
                out.append(Finding("warning", "agent", rel,
                                   "no label plate (label: \"\"): the agent can never read this room's number, so "
                                   "it can never be a goal, nor help the agent follow the numbering",
                                   "remove 'label: \"\"' so the plate shows the number"))
            elif r.number not in r.label_text:
                out.append(Finding("warning", "agent", rel,
                                   f"its plate reads {r.label_text!r}, which does not contain the number: the agent "
                                   "confirms a room by reading its number", "put the number on the plate"))
        here = sorted((r.number for r in f.rooms), key=lambda n: (len(n), n))
        example = f"{here[0]}-{here[-1]}" if here else "101-112"
        for si, s in enumerate(f.signs):
            sel = f"{fel}.signs[{si}] (sign {s.id})"
            for ki, row in enumerate(s.rows):
                if rooms_in_text(row.text, numbers):
                    continue
                if re.search(r"\d", row.text):
                    problem = (f"row {ki} {row.text!r} names no room of this building: the agent matches rows "
                               "by room numbers and ranges")
                else:
                    problem = (f"row {ki} {row.text!r} has no room number or range: the agent cannot use it "
                               "(it does not know which rooms a department holds)")
                out.append(Finding("warning", "agent", sel, problem,
                                   f"add the room range the arrow leads to, e.g. '{example} {row.text.strip()}'"))
    return out


def validate_world(source: str | Path) -> WorldReport:
    """Run every check on a floor plan (a file or a built-in world name).

    Returns:
        The report; ``plan`` is None when the file does not load (its loading errors are listed).
    """
    try:
        plan = load_floorplan(source)
    except FloorPlanError as exc:
        findings = _load_findings(exc.issues)
        if not any(k in i.problem for i in exc.issues for k in ("no such floor-plan file", "not a floor-plan file")):
            findings.append(Finding("warning", "load", "plan", "the walls, clearance, connectivity, sign-arrow and "
                                    "agent checks run once the file loads", "fix the errors above"))
        return WorldReport(str(source), None, findings)
    return WorldReport(str(source), plan, check_plan(plan))


def check_plan(plan: FloorPlan) -> list[Finding]:
    """The checks of stage 2 on a plan that loads, errors first."""
    findings = check_walls(plan) + check_clearance(plan) + check_connectivity(plan) + check_sign_arrows(plan)
    findings += check_agent_use(plan)
    return sorted(findings, key=lambda f: f.severity != "error")


# ----------------------------------------------------------------------------------------------
# Suites
# ----------------------------------------------------------------------------------------------


def check_suite(suite: Suite, cache_dir: Path | None = None) -> list[Finding]:
    """Check every task of a suite: world, start pose, goal present and reachable, time limit.

    A world with errors makes each of its tasks an error (the world's own findings are listed once);
    world warnings are not repeated here (``reasonnav world validate`` shows them).

    Args:
        suite: the loaded suite.
        cache_dir: where generator specs are written (default: a temporary folder).

    Returns:
        Every problem found, errors first.
    """
    from reasonnav.evaluation import SuiteError, resolve_goal, resolve_world
    from reasonnav.sim.goalcheck import check_goal
    from reasonnav.sim.layout import room_door_outside

    out: list[Finding] = []
    worlds: dict[str, WorldReport | Finding] = {}
    tmp = None
    if cache_dir is None:
        tmp = tempfile.TemporaryDirectory(prefix="reasonnav-suite-")
        cache_dir = Path(tmp.name)
    try:
        for ti, task in enumerate(suite.tasks):
            el = f"tasks[{ti}] ({task.id})"
            try:
                world = resolve_world(task.world, suite.base_dir, cache_dir)
            except SuiteError as exc:
                out.append(Finding("error", "task", f"{el}.world", str(exc), "use generate:seed=N,rooms=R,floors=F"))
                continue
            if world not in worlds:
                report = validate_world(world)
                worlds[world] = report
                for f in report.errors():
                    out.append(Finding("error", f.check, f"world {task.world}: {f.element}", f.problem, f.fix))
            report = worlds[world]
            assert isinstance(report, WorldReport)
            if report.plan is None or report.errors():
                out.append(Finding("error", "task", f"{el}.world", f"world {task.world!r} has errors (listed above)",
                                   f"run: reasonnav world validate {task.world}"))
                continue
            plan = report.plan
            start = Start(**task.start) if task.start else plan.start
            start_findings = check_clearance(plan, start, element=f"{el}.start")
            out += start_findings
            if not math.isfinite(task.time_limit) or task.time_limit <= 0:
                out.append(Finding("error", "task", f"{el}.time_limit", f"must be a positive number of seconds "
                                   f"(got {task.time_limit})", "use the paper's 900"))
            try:
                goal = resolve_goal(task.goal, world, task.start)
                found = check_goal(plan, goal, start.floor)
            except (SuiteError, ValueError) as exc:
                out.append(Finding("error", "task", f"{el}.goal", str(exc),
                                   "name a room number of the plan or a staff name in its directory"))
                continue
            if found is None or any(f.severity == "error" for f in start_findings):
                continue
            floor, room = plan.room(found.room)
            if not room.label_text.strip():
                out.append(Finding("error", "task", f"{el}.goal", f"room {room.number} has no label plate: the "
                                   "episode can only end by timeout", "choose another goal or give the room a plate"))
            x, y = _room_inside(plan, room)
            if not reachability(plan, start).reaches(floor.level, x, y):
                out.append(Finding("error", "task", f"{el}.goal", f"room {room.number} cannot be reached from the "
                                   f"start ({start.x:g}, {start.y:g}, floor {start.floor}) by the robot",
                                   "check the route with reasonnav world validate"))
                continue
            if floor.level == start.floor:
                gx, gy, _ = room_door_outside(room, plan.wall_thickness)
                least = math.hypot(gx - start.x, gy - start.y) / ROBOT_TOP_SPEED
                if task.time_limit < least:
                    out.append(Finding("error", "task", f"{el}.time_limit",
                                       f"{task.time_limit:g} s is less than the straight-line time to room "
                                       f"{room.number}'s door at the robot's top speed ({least:.0f} s)",
                                       "raise the time limit (the paper uses 900 s)"))
    finally:
        if tmp is not None:
            tmp.cleanup()
    return sorted(out, key=lambda f: f.severity != "error")


def print_findings(findings: Sequence[Finding], strict: bool = False, file: TextIO | None = None) -> None:
    """Print one line per finding (errors first), to ``file`` (default stdout)."""
    for f in findings:
        print("  " + f.line(strict=strict), file=file or sys.stdout)
