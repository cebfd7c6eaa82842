"""The floor-plan format: the simulated world's input (documented in docs/floorplan.md).

A floor plan is a YAML (or JSON) file. Geometry is in metres in the map frame (x East, y North);
angles in the file are degrees counter-clockwise from East. Rooms and corridors are axis-aligned
rectangles of free space ``[x_min, y_min, x_max, y_max]``; everything else inside the building's
bounding box is solid wall. A room's door is a gap cut through the wall between the room and the
corridor it opens on.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

Rect = tuple[float, float, float, float]
Point = tuple[float, float]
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
    offset: float
    width: float = 1.0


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

    number: str
    rect: Rect
    door: Door
    zone: str = ""
    kind: str = "office"
    label: str | None = None
    label_side: Literal["left", "right"] = "right"
    occupant: str | None = None

    @property
    def label_text(self) -> str:
        """The text printed on the plate."""
        return self.number if self.label is None else self.label


class Corridor(_Strict):
    """A rectangle of open floor; overlapping or touching corridors are joined."""

    id: str
    rect: Rect


class SignRow(_Strict):
    """One row of a directional sign: an arrow glyph and its text (e.g. ``3001-3012``).

    ``arrow`` is relative to a viewer standing in front of the sign and facing it: ``forward``
    points away from the viewer (through the sign), ``backwards`` back toward the viewer.
    """

    arrow: Arrow
    text: str


class Sign(_Strict):
    """A directional sign plate.

    Attributes:
        id: unique id.
        pos: plate centre (x, y), metres.
        facing: direction the printed face points to, degrees CCW from East.
        height: plate centre height above the floor, metres.
        rows: at least one row.
    """

    id: str
    pos: Point
    facing: float
    rows: list[SignRow] = Field(min_length=1)
    height: float = 1.6


class Poster(_Strict):
    """A distractor: a plate with text that is neither a sign nor a room label."""

    id: str
    pos: Point
    facing: float
    text: str
    height: float = 1.5
    size: tuple[float, float] = (0.45, 0.35)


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

    id: str
    name: str
    role: Literal["doctor", "nurse", "patient"]
    pos: Point
    yaw: float = 0.0
    knows: list[str] = Field(default_factory=list)
    wrong_info_rate: float = 0.0
    walks_away_after: float | None = None


class Floor(_Strict):
    """One storey of the building."""

    level: int
    corridors: list[Corridor] = Field(min_length=1)
    rooms: list[Room] = Field(default_factory=list)
    signs: list[Sign] = Field(default_factory=list)
    posters: list[Poster] = Field(default_factory=list)
    npcs: list[Npc] = Field(default_factory=list)


class Elevator(_Strict):
    """An elevator: a car footprint that is the same on every floor it serves.

    Attributes:
        id: unique id.
        rect: car footprint [x_min, y_min, x_max, y_max], metres.
        door: the sliding door onto a corridor.
        floors: levels served.
        travel_time: seconds per floor travelled.
    """

    id: str
    rect: Rect
    door: Door
    floors: list[int] = Field(min_length=2)
    travel_time: float = 4.0


class Start(_Strict):
    """The robot's start pose."""

    floor: int
    x: float
    y: float
    yaw: float = 0.0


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

    name: str
    description: str = ""
    wall_height: float = 3.0
    wall_thickness: float = 0.2
    floor_height: float = 4.0
    floors: list[Floor] = Field(min_length=1)
    elevators: list[Elevator] = Field(default_factory=list)
    staff: dict[str, str] = Field(default_factory=dict)
    start: Start

    def floor(self, level: int) -> Floor:
        """The storey with this level; KeyError if there is none."""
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
