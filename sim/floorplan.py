"""The floor-plan format: the simulated world's input (documented in docs/floorplan.md).

A floor plan is a YAML (or JSON) file. Geometry is in metres in the map frame (x East, y North);
angles in the file are degrees counter-clockwise from East. Rooms and corridors are axis-aligned
rectangles of free space ``[x_min, y_min, x_max, y_max]``; everything else inside the building's
bounding box is solid wall. A room's door is a gap cut through the wall between the room and the
corridor it opens on.
"""

from __future__ import annotations

import importlib.resources
import json
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from reasonnav.errors import InputLimitError, brief, shorten

# -- Limits of what a floor plan may hold (documented in docs/floorplan.md, "Limits") ------------
MAX_FILE_BYTES = 4 * 1024 * 1024
"""Largest floor-plan file, bytes (a 200-room, 2-floor generated plan is about 100 KB)."""
MAX_NESTING = 32
"""Deepest nesting of mappings and lists in a plan file (a plan needs 6)."""
MAX_EXPANDED_VALUES = 1_000_000
"""Most values (scalars, lists, mappings) in a plan with every YAML alias written out."""
MAX_COORD = 10_000.0
"""Largest absolute value of any number in a plan (coordinates, metres: +-10 km)."""
MAX_FLOOR_SPAN = 1000.0
"""Largest extent of one floor's free space along x or y, metres (the planner's grid is 0.1 m; the
generator's 800-room floor spans 857 m, the size ``reasonnav bench sim`` measures)."""
MAX_FLOOR_AREA = 400_000.0
"""Largest bounding-box area of one floor's free space, m^2 (4e7 cells of the 0.1 m planner grid)."""
MAX_TEXT = 100
"""Longest id, room number, label, sign row, poster text, name or role text, characters."""
MAX_DESCRIPTION = 2000
"""Longest plan description, characters."""
MAX_FLOORS = 50
MAX_ROOMS = 2000
"""Per floor; corridors, signs, posters and NPCs have the same limit."""
MAX_ELEVATORS = 50
MAX_STAFF = 10_000
MAX_ISSUES_SHOWN = 30
"""Problems listed in one FloorPlanError message (the count of the rest is given)."""
MIN_DOOR_WIDTH = 0.7
"""Narrowest door or elevator door, metres: the robot's 0.6 m diameter plus 0.1 m."""

#: A number in a plan: an int or a float, not a boolean or a string, within +-MAX_COORD.
Num = Annotated[float, Field(strict=True, ge=-MAX_COORD, le=MAX_COORD)]
#: An integer in a plan (floor levels): not a boolean.
Int = Annotated[int, Field(strict=True, ge=-1000, le=1000)]
#: A short text (ids, numbers, labels, names).
Text = Annotated[str, Field(max_length=MAX_TEXT)]
Rect = tuple[Num, Num, Num, Num]
Point = tuple[Num, Num]
WallSide = Literal["north", "south", "east", "west"]
Arrow = Literal["left", "right", "forward", "backwards"]


class _Strict(BaseModel):
    """Base model: unknown keys are errors."""

    model_config = ConfigDict(extra="forbid", frozen=False)


class Door(_Strict):
    """A doorway in one wall of a room (or elevator car).

    Attributes:
        wall: which side of the rectangle the door is on.
        offset: metres from the wall's western (north/south walls) or southern (east/west walls)
            end to the door's centre.
        width: metres.
    """

    wall: WallSide
    offset: Num
    width: Num = 1.0


class Room(_Strict):
    """A room with a number, a footprint and a door onto a corridor.

    Attributes:
        number: room number as printed on its label plate, e.g. "3027" or "B214".
        rect: footprint [x_min, y_min, x_max, y_max], metres.
        door: the doorway.
        zone: functional zone (consultation, support, examination, ...).
        kind: what the room is (office, examination, patient, operation, ...).
        label: text on the label plate beside the door; defaults to ``number``; "" for no plate.
        label_side: which side of the door the plate hangs on, seen from the corridor.
        occupant: staff member whose office this is, if any.
    """

    number: Text
    rect: Rect
    door: Door
    zone: Text = ""
    kind: Text = "office"
    label: Text | None = None
    label_side: Literal["left", "right"] = "right"
    occupant: Text | None = None

    @property
    def label_text(self) -> str:
        """The text printed on the plate."""
        return self.number if self.label is None else self.label


class Corridor(_Strict):
    """A rectangle of open floor; overlapping or touching corridors are joined."""

    id: Text
    rect: Rect


class SignRow(_Strict):
    """One row of a directional sign: an arrow glyph and its text (e.g. ``3001-3012``).

    ``arrow`` is relative to a viewer standing in front of the sign and facing it: ``forward``
    points away from the viewer (through the sign), ``backwards`` back toward the viewer.
    """

    arrow: Arrow
    text: Text


class Sign(_Strict):
    """A directional sign plate.

    Attributes:
        id: unique id.
        pos: plate centre (x, y), metres.
        facing: direction the printed face points to, degrees CCW from East.
        height: plate centre height above the floor, metres.
        rows: at least one row. In the file, rows may instead (or also) be written by compass
            direction, ``east: ["3005-3016"]``: :func:`compass_rows` turns them into arrows on load.
    """

    id: Text
    pos: Point
    facing: Num
    rows: list[SignRow] = Field(min_length=1, max_length=20)
    height: Num = 1.6

    @model_validator(mode="before")
    @classmethod
    def _compass(cls, data: Any) -> Any:
        """Rows written by compass direction (``east: [...]``) become viewer-relative rows on load."""
        return compass_rows(data)


class Poster(_Strict):
    """A distractor: a plate with text that is neither a sign nor a room label."""

    id: Text
    pos: Point
    facing: Num
    text: Text
    height: Num = 1.5
    size: tuple[Num, Num] = (0.45, 0.35)


class Npc(_Strict):
    """A person who answers questions.

    Attributes:
        id: unique id.
        name: how they are called (e.g. "Dr. Lee").
        role: doctor, nurse or patient (the paper's three knowledge bases).
        pos: standing position (x, y), metres.
        yaw: facing, degrees CCW from East.
        knows: room numbers this person can give directions to (besides what the role knows).
        wrong_info_rate: probability that an answer points the wrong way.
        walks_away_after: seconds after the episode start when this person leaves, if ever.
    """

    id: Text
    name: Text
    role: Literal["doctor", "nurse", "patient"]
    pos: Point
    yaw: Num = 0.0
    knows: list[Text] = Field(default_factory=list, max_length=MAX_ROOMS)
    wrong_info_rate: Num = 0.0
    walks_away_after: Num | None = None


class Floor(_Strict):
    """One storey of the building."""

    level: Int
    corridors: list[Corridor] = Field(min_length=1, max_length=MAX_ROOMS)
    rooms: list[Room] = Field(default_factory=list, max_length=MAX_ROOMS)
    signs: list[Sign] = Field(default_factory=list, max_length=MAX_ROOMS)
    posters: list[Poster] = Field(default_factory=list, max_length=MAX_ROOMS)
    npcs: list[Npc] = Field(default_factory=list, max_length=MAX_ROOMS)


class Elevator(_Strict):
    """An elevator: a car footprint that is the same on every floor it serves.

    Attributes:
        id: unique id.
        rect: car footprint [x_min, y_min, x_max, y_max], metres.
        door: the sliding door onto a corridor.
        floors: levels served.
        travel_time: seconds per floor travelled.
    """

    id: Text
    rect: Rect
    door: Door
    floors: list[Int] = Field(min_length=2, max_length=MAX_FLOORS)
    travel_time: Num = 4.0


class Start(_Strict):
    """The robot's start pose."""

    floor: Int
    x: Num
    y: Num
    yaw: Num = 0.0


class FloorPlan(_Strict):
    """A whole building.

    Attributes:
        name: short name.
        description: free text.
        wall_height: metres.
        wall_thickness: metres; rooms and corridors that share a wall are this far apart.
        floor_height: metres between storeys.
        floors: storeys, unique levels.
        elevators: shafts joining storeys.
        staff: staff directory, name -> room number.
        start: default start pose.
    """

    name: Text
    description: Annotated[str, Field(max_length=MAX_DESCRIPTION)] = ""
    wall_height: Num = 3.0
    wall_thickness: Num = 0.2
    floor_height: Num = 4.0
    floors: list[Floor] = Field(min_length=1, max_length=MAX_FLOORS)
    elevators: list[Elevator] = Field(default_factory=list, max_length=MAX_ELEVATORS)
    staff: dict[Text, Text] = Field(default_factory=dict, max_length=MAX_STAFF)
    start: Start

    def floor(self, level: int) -> Floor:
        """Return the storey with this level; KeyError if there is none."""
        for f in self.floors:
            if f.level == level:
                return f
        raise KeyError(f"no floor {level} in floor plan {self.name!r}")

    def room(self, number: str) -> tuple[Floor, Room]:
        """Find a room by number on any floor; KeyError if unknown."""
        for f in self.floors:
            for r in f.rooms:
                if r.number == number:
                    return f, r
        raise KeyError(f"no room {number!r} in floor plan {self.name!r}")


# ----------------------------------------------------------------------------------------------
# Errors, loading and dumping
# ----------------------------------------------------------------------------------------------

_WORLDS_PACKAGE = "reasonnav.sim"
_WORLDS_FOLDER = "worlds"
_TOL = 1e-6
NPC_CLEARANCE = 0.25
"""Metres of free space an NPC needs around its standing point (its body radius)."""
START_CLEARANCE = 0.25
"""Metres of free space the robot needs around its start position."""
START_NPC_CLEARANCE = 0.6
"""Metres between the start and a person's standing point: the robot's 0.3 m radius, the body's 0.25 m, 0.05 m."""
MIN_CORRIDOR_JOIN = 0.6
"""Metres of shared edge two touching corridors need to count as joined."""


@dataclass(frozen=True)
class PlanIssue:
    """One problem found in a floor plan.

    Attributes:
        element: which element, e.g. ``floors[0].rooms[3] (room 3004)``.
        field: which field of it, e.g. ``door.offset`` ("" when the element as a whole).
        problem: what is wrong, in words.
    """

    element: str
    field: str
    problem: str

    def __str__(self) -> str:
        where = f"{self.element}.{self.field}" if self.field else self.element
        return f"{where}: {self.problem}"


class FloorPlanError(ValueError):
    """A floor plan that cannot be read or is inconsistent.

    The message names the source file, the element and the field of every problem found.

    Attributes:
        source: the file (or ``<memory>``).
        issues: the problems found, in file order.
    """

    def __init__(self, source: str, issues: Sequence[PlanIssue] | str) -> None:
        if isinstance(issues, str):
            issues = [PlanIssue("plan", "", issues)]
        self.source = source
        self.issues: list[PlanIssue] = list(issues)
        source = shorten(str(source), 300)
        if len(self.issues) == 1:
            msg = f"{source}: {shorten(str(self.issues[0]), 400)}"
        else:
            shown = self.issues[:MAX_ISSUES_SHOWN]  # a broken generated plan can have thousands
            lines = "\n".join(f"  - {shorten(str(i), 400)}" for i in shown)
            more = len(self.issues) - len(shown)
            tail = f"\n  ... and {more} more" if more else ""
            msg = f"{source}: {len(self.issues)} problems in floor plan:\n{lines}{tail}"
        super().__init__(msg)


def list_worlds() -> list[str]:
    """Names of the built-in worlds (``sim/worlds/<name>.yaml``), sorted."""
    folder = importlib.resources.files(_WORLDS_PACKAGE) / _WORLDS_FOLDER
    names = [p.name.rsplit(".", 1)[0] for p in folder.iterdir() if p.name.endswith((".yaml", ".yml"))]
    return sorted(names)


def _read_text(source: str | Path) -> tuple[str, str, str]:
    """Resolve ``source`` to (display name, text, format) where format is "yaml" or "json"."""
    path = Path(source)
    if path.suffix.lower() in (".yaml", ".yml", ".json") or path.exists():
        if not path.is_file():
            raise FloorPlanError(str(source), f"no such floor-plan file (built-in worlds: {', '.join(list_worlds())})")
        try:
            size = path.stat().st_size
            if size > MAX_FILE_BYTES:
                raise FloorPlanError(str(source), f"file is {size} bytes, more than the limit of {MAX_FILE_BYTES}")
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise FloorPlanError(str(source), f"cannot read file: {exc}") from exc
        return str(source), text, "json" if path.suffix.lower() == ".json" else "yaml"
    name = str(source)
    if name not in list_worlds():
        raise FloorPlanError(
            name, f"not a floor-plan file nor a built-in world (built-in worlds: {', '.join(list_worlds())})"
        )
    res = importlib.resources.files(_WORLDS_PACKAGE) / _WORLDS_FOLDER / f"{name}.yaml"
    return f"{name}.yaml", res.read_text(encoding="utf-8"), "yaml"


def load_floorplan(source: str | Path) -> FloorPlan:
    """Load and validate a floor plan.

    Args:
        source: a path to a ``.yaml``/``.yml``/``.json`` file, or the name of a built-in world
            (see :func:`list_worlds`, e.g. ``"hospital"``).

    Returns:
        The validated plan.

    Raises:
        FloorPlanError: unreadable file, bad syntax, unknown keys, wrong types, missing fields, or
            any semantic problem found by :func:`validate_plan`.
    """
    display, text, fmt = _read_text(source)
    try:
        data = load_json_bounded(text) if fmt == "json" else load_yaml_bounded(text)
    except InputLimitError as exc:
        raise FloorPlanError(display, str(exc)) from None
    except json.JSONDecodeError as exc:
        raise FloorPlanError(display, f"invalid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}") from exc
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1} column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise FloorPlanError(display, f"invalid YAML{where}: {problem}") from exc
    plan = plan_from_data(data, source=display)
    validate_plan(plan, source=display)
    return plan


class _BoundedLoader(yaml.SafeLoader):
    """A SafeLoader that bounds nesting, alias expansion and duplicate keys before building anything.

    The depth check comes before PyYAML's recursive composer can overflow. Aliases are allowed, but
    the node graph is measured as if every alias were written out (memoised, so measuring is cheap)
    before any value is built: a "billion laughs" document costs its own size, never its expansion.
    """

    max_depth = MAX_NESTING
    max_values = MAX_EXPANDED_VALUES

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:  # noqa: D102 - PyYAML hook
        if self.check_event(yaml.AliasEvent):
            return super().compose_node(parent, index)
        self._depth += 1
        try:
            if self._depth > self.max_depth:
                mark = self.peek_event().start_mark
                raise InputLimitError(f"nesting deeper than {self.max_depth} levels at line {mark.line + 1}")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:  # noqa: D102 - PyYAML hook
        _check_duplicate_keys(self, node)
        return super().construct_mapping(node, deep=deep)


def _check_duplicate_keys(loader: Any, node: Any) -> None:
    """Raise on a mapping node that holds one scalar key twice (the line of both named)."""
    if isinstance(node, yaml.MappingNode):
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            if isinstance(key_node, yaml.ScalarNode):
                key = loader.construct_object(key_node)
                line = key_node.start_mark.line + 1
                if key in seen:
                    raise InputLimitError(f"duplicate key {brief(key)} at line {line} (also at line {seen[key]})")
                seen[key] = line


if getattr(yaml, "__with_libyaml__", False):

    class _CBoundedLoader(yaml.CSafeLoader):  # type: ignore[misc,name-defined]
        """libyaml's safe loader with the same duplicate-key check (nesting: see :func:`load_yaml_bounded`)."""

        def construct_mapping(self, node: Any, deep: bool = False) -> Any:  # noqa: D102 - PyYAML hook
            _check_duplicate_keys(self, node)
            return super().construct_mapping(node, deep=deep)

else:  # pragma: no cover - PyYAML without libyaml
    _CBoundedLoader = None  # type: ignore[assignment,misc]


def _measure_nodes(root: Any, max_depth: int, max_values: int) -> None:
    """Raise unless ``root``'s node graph, aliases written out, is within ``max_depth`` and ``max_values``."""
    sizes: dict[int, tuple[int, int]] = {}  # id(node) -> (values, depth) once measured
    active: set[int] = set()

    def measure(node: Any) -> tuple[int, int]:
        key = id(node)
        if key in sizes:
            return sizes[key]
        if key in active:
            raise InputLimitError(f"recursive YAML alias at line {node.start_mark.line + 1}")
        active.add(key)
        values, depth = 1, 1
        if isinstance(node, yaml.SequenceNode | yaml.MappingNode):
            children = node.value if isinstance(node, yaml.SequenceNode) else [n for kv in node.value for n in kv]
            for child in children:
                v, d = measure(child)
                values += v
                depth = max(depth, d + 1)
                if depth > max_depth:
                    raise InputLimitError(f"nesting deeper than {max_depth} levels (aliases written out) at line "
                                          f"{child.start_mark.line + 1}")
                if values > max_values:
                    raise InputLimitError(f"YAML aliases expand the document to more than {max_values} values "
                                          f"(line {child.start_mark.line + 1}): write it with fewer aliases")
        active.discard(key)
        sizes[key] = (values, depth)
        return values, depth

    measure(root)


def load_yaml_bounded(text: str, max_depth: int = MAX_NESTING, max_values: int = MAX_EXPANDED_VALUES) -> Any:
    """Parse YAML safely and boundedly: duplicate keys, deep nesting and alias bombs are errors.

    At most ``max_depth`` levels and ``max_values`` values with every alias written out, checked on
    the node graph before any value is built.

    Raises:
        InputLimitError: a duplicate key, nesting or alias expansion beyond the limits (line named).
        yaml.YAMLError: bad syntax.
    """
    if _CBoundedLoader is not None:
        # libyaml: the nesting is checked on the event stream first (iteratively, in C), so its
        # recursive composer never sees a document deeper than the limit; about 10x faster than
        # PyYAML's Python parser on an 800-room plan (3.0 -> 0.3 s).
        depth = 0
        try:
            for event in yaml.parse(text, Loader=yaml.CSafeLoader):
                if isinstance(event, yaml.CollectionStartEvent):
                    depth += 1
                    if depth > max_depth:
                        raise InputLimitError(
                            f"nesting deeper than {max_depth} levels at line {event.start_mark.line + 1}")
                elif isinstance(event, yaml.CollectionEndEvent):
                    depth -= 1
        except yaml.YAMLError as exc:  # libyaml's own bound (1000 levels), met while scanning ahead
            if "nesting depth" not in str(exc):
                raise
            mark = getattr(exc, "problem_mark", None)
            where = f" at line {mark.line + 1}" if mark is not None else ""
            raise InputLimitError(f"nesting deeper than {max_depth} levels{where}") from None
        loader: Any = _CBoundedLoader(text)
    else:
        loader = _BoundedLoader(text)
        loader.max_depth = max_depth
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _measure_nodes(node, max_depth, max_values)
        return loader.construct_document(node)
    finally:
        loader.dispose()


def load_json_bounded(text: str, max_depth: int = MAX_NESTING) -> Any:
    """Parse JSON with duplicate keys an error and nesting bounded by ``max_depth`` levels.

    Raises:
        InputLimitError: a duplicate key or nesting beyond the limit.
        json.JSONDecodeError: bad syntax.
    """
    def pairs(items: list[tuple[str, Any]]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k, v in items:
            if k in out:
                raise InputLimitError(f"duplicate key {brief(k)}")
            out[k] = v
        return out

    try:
        data = json.loads(text, object_pairs_hook=pairs)
    except RecursionError:
        raise InputLimitError(f"nesting deeper than {max_depth} levels") from None
    stack = [(data, 1)]
    while stack:  # iterative: the depth check itself cannot overflow
        node, depth = stack.pop()
        if isinstance(node, dict | list):
            if depth > max_depth:
                raise InputLimitError(f"nesting deeper than {max_depth} levels")
            stack.extend((v, depth + 1) for v in (node.values() if isinstance(node, dict) else node))
    return data


def plan_from_data(data: Any, source: str = "<memory>") -> FloorPlan:
    """Build a :class:`FloorPlan` from parsed YAML/JSON data, with readable errors.

    Only the schema is checked here (keys, types, required fields); see :func:`validate_plan`.

    Raises:
        FloorPlanError: naming the element and field of every schema error.
    """
    if not isinstance(data, dict):
        raise FloorPlanError(source, f"the top level must be a mapping of fields, got {type(data).__name__}")
    try:
        return FloorPlan.model_validate(data)
    except ValidationError as exc:
        issues = [_issue_from_pydantic(err, data) for err in exc.errors()]
        raise FloorPlanError(source, issues) from None


def dump_floorplan(plan: FloorPlan, path: str | Path) -> None:
    """Write a plan as YAML (``.yaml``/``.yml``) or JSON (``.json``); fields left at defaults are omitted."""
    path = Path(path)
    data = plan.model_dump(mode="json", exclude_defaults=True)
    # ``start`` and ``name`` have no defaults and stay; keep the key order of the model.
    if path.suffix.lower() == ".json":
        path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    else:
        path.write_text(yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=110), encoding="utf-8")


_LIST_LABELS = {
    "floors": ("level", "floor"),
    "rooms": ("number", "room"),
    "corridors": ("id", "corridor"),
    "signs": ("id", "sign"),
    "posters": ("id", "poster"),
    "npcs": ("id", "npc"),
    "elevators": ("id", "elevator"),
}


def _describe(name: str, index: int, item: Any) -> str:
    label = f"{name}[{index}]"
    key, word = _LIST_LABELS.get(name, ("", ""))
    if key and isinstance(item, dict) and item.get(key) is not None:
        label += f" ({word} {shorten(str(item[key]), 40)})"
    return label


def _issue_from_pydantic(err: dict[str, Any], data: Any) -> PlanIssue:
    loc = list(err.get("loc", ()))
    elem_parts: list[str] = []
    field_parts: list[str] = []
    node: Any = data
    i = 0
    # Walk the location: "<list name>, <index>" pairs of known element lists make the element.
    while i < len(loc):
        part = loc[i]
        nxt = loc[i + 1] if i + 1 < len(loc) else None
        if (
            not field_parts
            and isinstance(part, str)
            and part in _LIST_LABELS
            and isinstance(nxt, int)
            and isinstance(node, dict)
        ):
            seq = node.get(part)
            item = seq[nxt] if isinstance(seq, list) and 0 <= nxt < len(seq) else None
            elem_parts.append(_describe(part, nxt, item))
            node = item
            i += 2
            continue
        field_parts.append(f"[{part}]" if isinstance(part, int) else shorten(str(part), 60))
        i += 1
    element = ".".join(elem_parts) or "plan"
    field = ".".join(field_parts).replace(".[", "[")
    etype = err.get("type", "")
    msg = err.get("msg", "invalid value")
    if etype == "extra_forbidden":
        problem = f"unknown key {field_parts[-1]!r}" if field_parts else "unknown key"
    elif etype == "missing":
        problem = "required field is missing"
    elif etype == "too_short" and field.endswith("rows"):
        problem = "a sign needs at least one row"
    elif etype == "too_short":
        problem = f"needs at least one entry ({msg})"
    else:
        shown = brief(err.get("input"))  # bounded: never the repr of a whole expanded input
        if len(shown) > 60:
            shown = shown[:57] + "..."
        problem = f"{msg} (got {shown})"
    return PlanIssue(element, field, problem)


# ----------------------------------------------------------------------------------------------
# Geometry helpers
# ----------------------------------------------------------------------------------------------


def rect_overlap(a: Rect, b: Rect, tol: float = _TOL) -> bool:
    """Whether two rectangles share interior area (touching edges do not count)."""
    return min(a[2], b[2]) - max(a[0], b[0]) > tol and min(a[3], b[3]) - max(a[1], b[1]) > tol


def rect_contains(rect: Rect, x: float, y: float, tol: float = _TOL) -> bool:
    """Whether (x, y) lies inside or on the edge of ``rect``."""
    return rect[0] - tol <= x <= rect[2] + tol and rect[1] - tol <= y <= rect[3] + tol


def arrow_yaw(facing: float, arrow: Arrow) -> float:
    """Global direction of a sign arrow, degrees CCW from East in (-180, 180].

    A viewer reading the sign faces it, i.e. looks along ``facing + 180``. ``forward`` points away
    from the viewer through the sign, ``backwards`` back toward the viewer (along ``facing``),
    ``left``/``right`` are the viewer's left and right.

    Args:
        facing: the direction the sign's face points to, degrees CCW from East.
        arrow: the arrow glyph.
    """
    view = facing + 180.0
    offset = {"forward": 0.0, "backwards": 180.0, "left": 90.0, "right": -90.0}[arrow]
    yaw = (view + offset) % 360.0
    return yaw - 360.0 if yaw > 180.0 else yaw


COMPASS_YAW = {"east": 0.0, "north": 90.0, "west": 180.0, "south": -90.0}
"""Compass words a sign may use instead of rows (``east: ["3001-3012"]``), as map yaw in degrees."""


def compass_arrow(facing: float, direction: str) -> Arrow:
    """The viewer-relative arrow that points ``direction`` (``east``...) on a sign facing ``facing`` degrees.

    Raises:
        ValueError: no arrow of this sign points that way within 1 degree (the sign is not
            axis-aligned), or the word is not a compass direction.
    """
    if direction not in COMPASS_YAW:
        raise ValueError(f"{direction!r} is not a compass direction (use {', '.join(COMPASS_YAW)})")
    for arrow in ("forward", "backwards", "left", "right"):
        diff = (arrow_yaw(facing, arrow) - COMPASS_YAW[direction] + 180.0) % 360.0 - 180.0  # type: ignore[arg-type]
        if abs(diff) < 1.0:
            return arrow  # type: ignore[return-value]
    raise ValueError(
        f"a sign facing {facing} deg has no arrow pointing {direction}: compass rows need a facing of "
        "0, 90, 180 or -90 deg; write rows with arrows (left/right/forward/backwards) instead"
    )


def compass_rows(data: Any) -> Any:
    """Turn a sign mapping's compass keys (``north``/``south``/``east``/``west``: row texts) into rows.

    The new rows follow the sign's ``rows`` (if any), in the order the keys are written. Data that
    is not a mapping, or a sign whose ``facing`` is not a number, is returned for the schema to report.
    """
    if not isinstance(data, dict) or not any(k in data for k in COMPASS_YAW):
        return data
    facing = data.get("facing")
    if isinstance(facing, bool) or not isinstance(facing, int | float):
        return data
    data = dict(data)
    rows = list(data.get("rows") or [])
    for key in [k for k in data if k in COMPASS_YAW]:
        texts = data.pop(key)
        if isinstance(texts, str):
            texts = [texts]
        if not isinstance(texts, list):
            raise ValueError(f"{key}: must be a list of row texts (got {brief(texts)})")
        arrow = compass_arrow(float(facing), key)
        rows += [{"arrow": arrow, "text": t} for t in texts]
    data["rows"] = rows
    return data


def rooms_in_text(text: str, numbers: Iterable[str]) -> list[str]:
    """Room numbers (among ``numbers``) that a sign row's text refers to.

    Understands ranges such as ``3001-3012``, ``B201 - B220``, ``101 to 120``, ``1-101 to 1-120``
    or ``3.020-3.040`` and single labels separated by commas or spaces, in every format
    :mod:`reasonnav.labels` reads. A range covers every room of the same series (prefix, block)
    whose number lies between the two ends, inclusive.

    Args:
        text: the row text.
        numbers: the known room numbers.

    Returns:
        The matching room numbers, in the order of ``numbers``.
    """
    from reasonnav.labels import rooms_in_text as _rooms_in_text

    return _rooms_in_text(text, numbers)


def _door_gap(rect: Rect, door: Door, t: float) -> Rect:
    # Imported lazily: layout imports this module.
    from reasonnav.sim.layout import door_gap

    return door_gap(rect, door, t)


def _door_outer_edge(rect: Rect, door: Door, t: float) -> tuple[str, float, float, float]:
    """Return the gap's outer edge as (axis, coordinate, lo, hi): a segment of constant ``axis``."""
    gx0, gy0, gx1, gy1 = _door_gap(rect, door, t)
    if door.wall == "north":
        return ("y", gy1, gx0, gx1)
    if door.wall == "south":
        return ("y", gy0, gx0, gx1)
    if door.wall == "east":
        return ("x", gx1, gy0, gy1)
    return ("x", gx0, gy0, gy1)


def _segment_covered(edge: tuple[str, float, float, float], rects: Iterable[Rect]) -> bool:
    """Whether an axis-aligned segment lies inside the union of ``rects`` (edges included)."""
    axis, c, lo, hi = edge
    spans = []
    for r in rects:
        if axis == "y" and r[1] - _TOL <= c <= r[3] + _TOL:
            spans.append((r[0], r[2]))
        elif axis == "x" and r[0] - _TOL <= c <= r[2] + _TOL:
            spans.append((r[1], r[3]))
    reach = lo
    for a, b in sorted(spans):
        if a > reach + _TOL:
            break
        reach = max(reach, b)
    return reach >= hi - _TOL


def floor_free_rects(plan: FloorPlan, floor: Floor, doors: bool = True) -> list[Rect]:
    """Free-space rectangles of one floor: corridors, rooms, elevator cars, and door gaps."""
    rects: list[Rect] = [c.rect for c in floor.corridors] + [r.rect for r in floor.rooms]
    if doors:
        rects += [_door_gap(r.rect, r.door, plan.wall_thickness) for r in floor.rooms]
    for e in plan.elevators:
        if floor.level in e.floors:
            rects.append(e.rect)
            if doors:
                rects.append(_door_gap(e.rect, e.door, plan.wall_thickness))
    return rects


def in_free_space(rects: Sequence[Rect], x: float, y: float, clearance: float = 0.0) -> bool:
    """Whether (x, y) and a ring of points ``clearance`` metres around it lie in ``rects``' union."""
    pts = [(x, y)]
    if clearance > 0:
        pts += [
            (x + clearance * math.cos(a), y + clearance * math.sin(a)) for a in [k * math.pi / 8 for k in range(16)]
        ]
    return all(any(rect_contains(r, px, py) for r in rects) for px, py in pts)


# ----------------------------------------------------------------------------------------------
# Semantic validation
# ----------------------------------------------------------------------------------------------


def _rect_issue(rect: Rect) -> str | None:
    if not all(math.isfinite(v) for v in rect):
        return f"coordinates must be finite numbers (got {list(rect)})"
    if rect[0] >= rect[2]:
        return f"x_min must be < x_max (got [{rect[0]}, {rect[1]}, {rect[2]}, {rect[3]}])"
    if rect[1] >= rect[3]:
        return f"y_min must be < y_max (got [{rect[0]}, {rect[1]}, {rect[2]}, {rect[3]}])"
    return None


def _door_fit_issue(rect: Rect, door: Door) -> str | None:
    length = rect[2] - rect[0] if door.wall in ("north", "south") else rect[3] - rect[1]
    if door.width <= 0:
        return f"width must be > 0 m (got {door.width})"
    if door.width < MIN_DOOR_WIDTH - _TOL:
        return f"width {door.width} m is narrower than the robot needs ({MIN_DOOR_WIDTH} m: its 0.6 m diameter + 0.1 m)"
    if door.offset - door.width / 2 < -_TOL or door.offset + door.width / 2 > length + _TOL:
        return (
            f"door (offset {door.offset} m, width {door.width} m) does not fit within the {door.wall} wall "
            f"({length:.2f} m long): need width/2 <= offset <= {length:.2f} - width/2"
        )
    return None


def _corridor_components(corridors: Sequence[Corridor]) -> list[list[int]]:
    """Group corridors joined by overlap or by a shared edge >= MIN_CORRIDOR_JOIN."""
    n = len(corridors)
    parent = list(range(n))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i in range(n):
        for j in range(i + 1, n):
            a, b = corridors[i].rect, corridors[j].rect
            ox = min(a[2], b[2]) - max(a[0], b[0])
            oy = min(a[3], b[3]) - max(a[1], b[1])
            if (
                (ox > _TOL and oy > _TOL)
                or (ox >= MIN_CORRIDOR_JOIN - _TOL and oy > -_TOL)
                or (oy >= MIN_CORRIDOR_JOIN - _TOL and ox > -_TOL)
            ):
                parent[find(i)] = find(j)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    return list(groups.values())


def plan_issues(plan: FloorPlan) -> list[PlanIssue]:
    """Every semantic problem of a schema-valid plan (empty when the plan is consistent).

    See :func:`validate_plan` for the rules.
    """
    issues: list[PlanIssue] = []
    t = plan.wall_thickness

    def add(element: str, field: str, problem: str) -> None:
        issues.append(PlanIssue(element, field, problem))

    if not t > 0:
        add("plan", "wall_thickness", f"must be > 0 m (got {t})")
    for fname in ("wall_height", "floor_height"):
        if not getattr(plan, fname) > 0:
            add("plan", fname, f"must be > 0 m (got {getattr(plan, fname)})")

    levels: dict[int, int] = {}
    for fi, floor in enumerate(plan.floors):
        if floor.level in levels:
            add(
                f"floors[{fi}] (floor {floor.level})",
                "level",
                f"duplicate floor level {floor.level} (also floors[{levels[floor.level]}])",
            )
        else:
            levels[floor.level] = fi

    ids: dict[str, str] = {}
    numbers: dict[str, str] = {}

    def claim_id(value: str, element: str) -> None:
        if value in ids:
            add(element, "id", f"duplicate id {value!r} (also {ids[value]})")
        else:
            ids[value] = element

    # Per-element checks and element names.
    for fi, floor in enumerate(plan.floors):
        fel = f"floors[{fi}] (floor {floor.level})"
        cor_el = [f"{fel}.corridors[{ci}] (corridor {c.id})" for ci, c in enumerate(floor.corridors)]
        room_el = [f"{fel}.rooms[{ri}] (room {r.number})" for ri, r in enumerate(floor.rooms)]
        good_cor: list[int] = []
        good_room: list[int] = []
        for ci, c in enumerate(floor.corridors):
            claim_id(c.id, cor_el[ci])
            if (p := _rect_issue(c.rect)) is not None:
                add(cor_el[ci], "rect", p)
            else:
                good_cor.append(ci)
        for ri, r in enumerate(floor.rooms):
            if not r.number.strip():
                add(room_el[ri], "number", "room number must not be empty")
            if r.number in numbers:
                add(room_el[ri], "number", f"duplicate room number {r.number!r} (also {numbers[r.number]})")
            else:
                numbers[r.number] = room_el[ri]
            if (p := _rect_issue(r.rect)) is not None:
                add(room_el[ri], "rect", p)
                continue
            good_room.append(ri)
            if (p := _door_fit_issue(r.rect, r.door)) is not None:
                add(room_el[ri], "door", p)
        # Overlaps: rooms overlap nothing; corridors may overlap corridors. Room pairs by a sweep
        # along x (rooms sorted by their west edge: one whose west edge lies east of another's east
        # edge overlaps none after it), reported in plan order as a pairwise loop would.
        pos = {ri: k for k, ri in enumerate(good_room)}
        by_x = sorted(good_room, key=lambda ri: floor.rooms[ri].rect[0])
        partners: dict[int, list[int]] = {ri: [] for ri in good_room}
        for k, ri in enumerate(by_x):
            ra = floor.rooms[ri].rect
            for rj in by_x[k + 1 :]:
                rb = floor.rooms[rj].rect
                if rb[0] >= ra[2] - _TOL:
                    break
                if rect_overlap(ra, rb):
                    first, second = (ri, rj) if pos[ri] < pos[rj] else (rj, ri)
                    partners[first].append(second)
        for ri in good_room:
            ra = floor.rooms[ri].rect
            for rj in sorted(partners[ri], key=pos.__getitem__):
                add(room_el[rj], "rect", f"overlaps {room_el[ri]}")
            for ci in good_cor:
                if rect_overlap(ra, floor.corridors[ci].rect):
                    add(room_el[ri], "rect", f"overlaps {cor_el[ci]}")
        # Doors must open onto a corridor.
        corridor_rects = [floor.corridors[ci].rect for ci in good_cor]
        for ri in good_room:
            r = floor.rooms[ri]
            if t > 0 and _door_fit_issue(r.rect, r.door) is None:
                if not _segment_covered(_door_outer_edge(r.rect, r.door, t), corridor_rects):
                    add(
                        room_el[ri],
                        "door",
                        f"door on the {r.door.wall} wall (offset {r.door.offset} m) is on no wall shared with a "
                        f"corridor: its gap through the {t} m wall does not reach a corridor",
                    )
        # Corridors form one network.
        if len(good_cor) == len(floor.corridors) and len(floor.corridors) > 1:
            comps = _corridor_components(floor.corridors)
            if len(comps) > 1:
                main = max(comps, key=len)
                for comp in comps:
                    if comp is main:
                        continue
                    for ci in comp:
                        add(
                            cor_el[ci],
                            "rect",
                            f"not joined to the rest of the corridors (needs an overlap or a shared edge of "
                            f">= {MIN_CORRIDOR_JOIN} m)",
                        )

        free = [floor.corridors[ci].rect for ci in good_cor] + [floor.rooms[ri].rect for ri in good_room]
        if free:  # the planner's 0.1 m grid spans the floor: bound its size
            span_x = max(r[2] for r in free) - min(r[0] for r in free)
            span_y = max(r[3] for r in free) - min(r[1] for r in free)
            if max(span_x, span_y) > MAX_FLOOR_SPAN:
                add(fel, "", f"corridors and rooms span {span_x:.0f} m x {span_y:.0f} m: more than the limit of "
                    f"{MAX_FLOOR_SPAN:.0f} m along x or y")
            elif span_x * span_y > MAX_FLOOR_AREA:
                add(fel, "", f"corridors and rooms span {span_x:.0f} m x {span_y:.0f} m = {span_x * span_y:.0f} m2: "
                    f"more than the limit of {MAX_FLOOR_AREA:.0f} m2")
        if t > 0:
            free += [_door_gap(floor.rooms[ri].rect, floor.rooms[ri].door, t) for ri in good_room]
        for e in plan.elevators:
            if floor.level in e.floors and _rect_issue(e.rect) is None:
                free.append(e.rect)
                if t > 0:
                    free.append(_door_gap(e.rect, e.door, t))
        for si, s in enumerate(floor.signs):
            el = f"{fel}.signs[{si}] (sign {s.id})"
            claim_id(s.id, el)
            for ki, row in enumerate(s.rows):
                if not row.text.strip():
                    add(el, f"rows[{ki}].text", "sign row text must not be empty")
            _check_plate(add, el, s.pos, s.facing, s.height, plan.wall_height, free)
        for pi, p in enumerate(floor.posters):
            el = f"{fel}.posters[{pi}] (poster {p.id})"
            claim_id(p.id, el)
            if not p.text.strip():
                add(el, "text", "poster text must not be empty")
            _check_plate(add, el, p.pos, p.facing, p.height, plan.wall_height, free)
        for ni, n in enumerate(floor.npcs):
            el = f"{fel}.npcs[{ni}] (npc {n.id})"
            claim_id(n.id, el)
            if not in_free_space(free, n.pos[0], n.pos[1]):
                add(el, "pos", f"({n.pos[0]}, {n.pos[1]}) is not inside a corridor or room (free space)")
            elif not in_free_space(free, n.pos[0], n.pos[1], NPC_CLEARANCE):
                add(el, "pos", f"({n.pos[0]}, {n.pos[1]}) is closer than {NPC_CLEARANCE} m to a wall")
            if not 0.0 <= n.wrong_info_rate <= 1.0:
                add(el, "wrong_info_rate", f"must be within [0, 1] (got {n.wrong_info_rate})")
            if n.walks_away_after is not None and n.walks_away_after < 0:
                add(el, "walks_away_after", f"must be >= 0 s (got {n.walks_away_after})")

    # Elevators.
    for ei, e in enumerate(plan.elevators):
        el = f"elevators[{ei}] (elevator {e.id})"
        claim_id(e.id, el)
        if (p := _rect_issue(e.rect)) is not None:
            add(el, "rect", p)
            continue
        if (p := _door_fit_issue(e.rect, e.door)) is not None:
            add(el, "door", p)
        if not e.travel_time > 0:
            add(el, "travel_time", f"must be > 0 s (got {e.travel_time})")
        if len(set(e.floors)) != len(e.floors):
            add(el, "floors", f"lists a floor twice ({e.floors})")
        for lvl in e.floors:
            if lvl not in levels:
                add(el, "floors", f"serves floor {lvl}, which does not exist (floors: {sorted(levels)})")
                continue
            fi = levels[lvl]
            floor = plan.floors[fi]
            fel = f"floors[{fi}] (floor {lvl})"
            for ri, r in enumerate(floor.rooms):
                if _rect_issue(r.rect) is None and rect_overlap(e.rect, r.rect):
                    add(el, "rect", f"overlaps {fel}.rooms[{ri}] (room {r.number})")
            for ci, c in enumerate(floor.corridors):
                if _rect_issue(c.rect) is None and rect_overlap(e.rect, c.rect):
                    add(el, "rect", f"overlaps {fel}.corridors[{ci}] (corridor {c.id}); a car sits behind a wall")
            if t > 0 and _door_fit_issue(e.rect, e.door) is None:
                rects = [c.rect for c in floor.corridors if _rect_issue(c.rect) is None]
                if not _segment_covered(_door_outer_edge(e.rect, e.door, t), rects):
                    add(el, "door", f"door on the {e.door.wall} wall does not open onto a corridor on floor {lvl}")
        for ej in range(ei):
            o = plan.elevators[ej]
            if _rect_issue(o.rect) is None and set(o.floors) & set(e.floors) and rect_overlap(o.rect, e.rect):
                add(el, "rect", f"overlaps elevators[{ej}] (elevator {o.id})")

    # Knowledge and directory.
    for fi, floor in enumerate(plan.floors):
        for ni, n in enumerate(floor.npcs):
            for k, num in enumerate(n.knows):
                if num not in numbers:
                    add(
                        f"floors[{fi}] (floor {floor.level}).npcs[{ni}] (npc {n.id})",
                        f"knows[{k}]",
                        f"unknown room {num!r}",
                    )
    for name, num in plan.staff.items():
        if num not in numbers:
            add("staff", name, f"names unknown room {num!r}")

    # Start pose.
    s = plan.start
    if s.floor not in levels:
        add("start", "floor", f"floor {s.floor} does not exist (floors: {sorted(levels)})")
    else:
        floor = plan.floors[levels[s.floor]]
        free = floor_free_rects(plan, floor)
        if not in_free_space(free, s.x, s.y):
            add("start", "x", f"start ({s.x}, {s.y}) is not in free space (a corridor or room) on floor {s.floor}")
        elif not in_free_space(free, s.x, s.y, START_CLEARANCE):
            add("start", "x", f"start ({s.x}, {s.y}) is closer than {START_CLEARANCE} m to a wall")
        for n in floor.npcs:
            if math.dist(n.pos, (s.x, s.y)) < START_NPC_CLEARANCE:
                add("start", "x", f"start ({s.x}, {s.y}) is {math.dist(n.pos, (s.x, s.y)):.2f} m from npc {n.id} at "
                    f"({n.pos[0]}, {n.pos[1]}): the robot would start inside them (need {START_NPC_CLEARANCE} m)")
    return issues


def _check_plate(
    add: Any, el: str, pos: Point, facing: float, height: float, wall_height: float, free: Sequence[Rect]
) -> None:
    """Check a sign or poster: inside free space, facing into free space, below the ceiling."""
    x, y = pos
    if not in_free_space(free, x, y):
        add(el, "pos", f"({x}, {y}) is not inside a corridor or room (free space)")
        return
    fx = x + 0.3 * math.cos(math.radians(facing))
    fy = y + 0.3 * math.sin(math.radians(facing))
    if not in_free_space(free, fx, fy):
        add(el, "facing", f"face ({facing} deg) points into a wall: the point 0.3 m in front is not free space")
    if not 0.0 < height < wall_height:
        add(el, "height", f"must be between 0 and the wall height {wall_height} m (got {height})")


def validate_plan(plan: FloorPlan, source: str = "<memory>") -> FloorPlan:
    """Check a plan's consistency; raise with every problem found.

    Rules: rectangles have ``x_min < x_max`` and ``y_min < y_max``; floor levels, room numbers
    (across floors) and ids (across the whole plan) are unique; rooms overlap no room, corridor or
    elevator (corridors may overlap or touch corridors); a floor's corridors form one network; a
    door fits within its wall and its gap through the wall (:func:`reasonnav.sim.layout.door_gap`)
    reaches a corridor; every sign has rows with text; signs, posters and NPCs stand in free space
    (NPCs with :data:`NPC_CLEARANCE`), plates face into free space; elevators serve existing
    floors, overlap nothing there, and their door opens onto a corridor on each; NPC ``knows`` and
    the staff directory name existing rooms; the start pose is on an existing floor in free space.

    Args:
        plan: the plan.
        source: file name for messages.

    Returns:
        ``plan`` itself, for chaining.

    Raises:
        FloorPlanError: listing every problem, each naming element and field.
    """
    issues = plan_issues(plan)
    if issues:
        raise FloorPlanError(source, issues)
    return plan
