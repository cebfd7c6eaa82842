"""The pybullet building: walls, floors, doors, plates, signs, posters, people and elevators.

:class:`SimWorld` turns a :class:`~reasonnav.sim.floorplan.FloorPlan` into static pybullet bodies in a
DIRECT client (no window). Geometry:

* Floor ``level`` sits at ``z = rank(level) * plan.floor_height`` (floors stacked in level order). Each
  floor has a slab (top at its z) and a ceiling plate at ``wall_height``, so storeys never see each other.
* Walls are the complement of the floor's free space (corridors, rooms, door gaps, elevator cars and
  their gaps: the same rectangles as :func:`reasonnav.sim.layout.free_space`) inside the plan bounds
  grown by one wall thickness. The free rectangles' edges cut the plane into an irregular grid whose
  cells are wholly free or wholly solid, so walls are exact (no raster rounding); solid cells are merged
  into boxes (horizontal runs, then identical runs stacked vertically) and written as one triangle mesh
  per floor (visual and static concave collision shape: one body, cheap to render and ray-cast).
  Door gaps get a header from 2.1 m up to the wall height.
* Every room gets a door body (a wooden frame on the corridor face and an open leaf inside the room,
  label ``door``) and, unless its label is ``""``, a label plate (0.30 x 0.12 m textured quad, centre
  1.5 m above the floor, 0.02 m off the corridor face, on ``label_side`` as seen from the corridor,
  label ``room label``).
* Signs and posters are textured quads at their pose, on a thin dark backing; mounted on a bracket when
  a wall lies within 0.4 m behind them, otherwise on a pole (the pole has a collision shape).
* People are one body each (label ``person``, one segmentation id): a 1.7 m human silhouette of up to 16
  primitives (:func:`person_parts`: legs in dark trousers, shoes, torso, arms, hands, neck, head, hair;
  a doctor's white coat, a nurse's green scrubs, a patient's blue gown) that OpenCV's HOG people detector
  finds, on a plain collision cylinder (radius ``NPC_RADIUS``) for lidar and contact;
  :meth:`SimWorld.update` moves or hides them as :class:`reasonnav.sim.npc.People` says
  (:meth:`SimWorld.place_npc` stages one by hand).
* Elevators: on every served floor a steel frame and two sliding door panels in the door gap (label
  ``elevator``; the panels part by the car's ``door_open_fraction`` when the car is at that floor)
  and a call-button panel (label ``button panel``) right of the door, seen from the corridor.

``labels`` maps body unique ids to detector labels and ``elements`` to the floor-plan element; the
segmentation image from :meth:`SimWorld.render` holds body unique ids, so the simulated detector maps
pixels to labels. ``elements`` is for evaluation only: the agent never reads it.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p

from reasonnav.sim import textures
from reasonnav.sim.elevator import PANEL_HEIGHT, PANEL_OFFSET
from reasonnav.sim.floorplan import Elevator, FloorPlan, Npc, Poster, Rect, Room, Sign
from reasonnav.sim.layout import door_gap, door_outside, plan_bounds
from reasonnav.sim.render_mirror import RenderMirror, ShapeRecipe, recipe_radius
from reasonnav.sim.view_cull import ViewCuller

DOOR_HEIGHT = 2.1
"""Metres: top of every doorway (rooms and elevators); wall above it."""
LABEL_HEIGHT = 1.5
"""Metres: label plate centre above the floor."""
PLATE_OFFSET = 0.02
"""Metres: label plates stand this far off the wall's corridor face."""
SLAB = 0.1
"""Metres: thickness of floor slabs and ceiling plates."""
HIDDEN_Z = -100.0
PARK_DX = 10000.0
"""Metres: inactive floors are shifted this far East (per rank) so the renderer skips them."""
"""Metres: where bodies that have left the scene are parked."""

WALL_RGBA = (0.88, 0.86, 0.80, 1.0)
#: The tiny renderer's light for every frame (directional, no specular: flat quads shade to one colour).
LIGHT_DIRECTION = (0.4, 0.3, 1.0)
LIGHT_AMBIENT = 0.85
LIGHT_DIFFUSE = 0.3
FLOOR_RGBA = (0.45, 0.42, 0.40, 1.0)
CEILING_RGBA = (0.95, 0.95, 0.95, 1.0)
DOOR_FRAME_RGBA = (0.55, 0.27, 0.07, 1.0)
DOOR_LEAF_RGBA = (0.72, 0.45, 0.20, 1.0)
STEEL_RGBA = (0.62, 0.65, 0.68, 1.0)
ELEVATOR_DOOR_RGBA = (0.75, 0.78, 0.80, 1.0)
BACKING_RGBA = (0.20, 0.20, 0.22, 1.0)
SKIN_RGBA = (0.88, 0.70, 0.58, 1.0)
HAIR_RGBA = (0.16, 0.11, 0.08, 1.0)
SHOE_RGBA = (0.10, 0.09, 0.09, 1.0)
CLOTHES_RGBA = {
    "doctor": (0.96, 0.96, 0.96, 1.0),
    "nurse": (0.22, 0.58, 0.52, 1.0),
    "patient": (0.50, 0.66, 0.90, 1.0),
}
"""Top colour by role: a doctor's white coat, a nurse's green scrubs, a patient's blue gown."""
TROUSERS_RGBA = {
    "doctor": (0.16, 0.18, 0.26, 1.0),
    "nurse": (0.12, 0.36, 0.34, 1.0),
    "patient": (0.22, 0.27, 0.42, 1.0),
}
"""Trousers by role: dark, so legs stand out from the floor and walls."""
SHIRT_RGBA = (0.20, 0.30, 0.50, 1.0)
"""The doctor's shirt, seen in the opening of the coat."""
NPC_RADIUS = 0.22
"""Metres: the person's collision cylinder (lidar and robot collision)."""
NPC_HEIGHT = 1.7
"""Metres: top of the head above the floor."""
MAX_VISUAL_SHAPES = 16
"""pybullet's limit on shapes in one visual shape array (more crash ``createMultiBody``)."""

LABEL_DOOR = "door"
LABEL_ROOM_LABEL = "room label"
LABEL_SIGN = "directions sign"
LABEL_PERSON = "person"
LABEL_ELEVATOR = "elevator"
LABEL_BUTTON_PANEL = "button panel"
LABEL_POSTER = "poster"


class WorldError(ValueError):
    """A floor plan the simulator cannot build, or a bad request to the world."""


Box = tuple[float, float, float, float, float, float]
"""(x0, y0, z0, x1, y1, z1) metres."""


def free_rects(plan: FloorPlan, level: int, doors: bool = True) -> list[Rect]:
    """Free-space rectangles of one floor (what :func:`reasonnav.sim.layout.free_space` rasterises).

    Args:
        plan: the plan.
        level: the floor.
        doors: include door gaps.

    Returns:
        Rectangles [x0, y0, x1, y1], metres.
    """
    floor = plan.floor(level)
    t = plan.wall_thickness
    rects: list[Rect] = [c.rect for c in floor.corridors] + [r.rect for r in floor.rooms]
    if doors:
        rects += [door_gap(r.rect, r.door, t) for r in floor.rooms]
    for e in plan.elevators:
        if level in e.floors:
            rects.append(e.rect)
            if doors:
                rects.append(door_gap(e.rect, e.door, t))
    return rects


def _solid_grid(free: Sequence[Rect], bounds: Rect) -> tuple[list[float], list[float], np.ndarray]:
    """Cut ``bounds`` by the free rectangles' edges; return (xs, ys, solid[row, col]) of that grid."""
    bx0, by0, bx1, by1 = bounds
    xs = sorted({bx0, bx1, *[min(max(v, bx0), bx1) for r in free for v in (r[0], r[2])]})
    ys = sorted({by0, by1, *[min(max(v, by0), by1) for r in free for v in (r[1], r[3])]})
    xs_a, ys_a = np.array(xs), np.array(ys)
    cx = (xs_a[:-1] + xs_a[1:]) / 2.0
    cy = (ys_a[:-1] + ys_a[1:]) / 2.0
    solid = np.ones((len(cy), len(cx)), dtype=bool)
    for r in free:
        cols = (cx > r[0]) & (cx < r[2])
        rows = (cy > r[1]) & (cy < r[3])
        solid[np.ix_(rows, cols)] = False
    return xs, ys, solid


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) index runs of True in a 1D bool array."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(), strict=True))


def wall_rects(free: Sequence[Rect], bounds: Rect) -> list[Rect]:
    """Merge the solid part of ``bounds`` (everything not in ``free``) into few rectangles.

    The edges of the free rectangles cut the bounds into an irregular grid whose cells are wholly free
    or wholly solid; solid cells are merged into horizontal runs, and identical runs in consecutive rows
    are stacked into one rectangle.

    Args:
        free: free rectangles.
        bounds: the extent to fill.

    Returns:
        Solid rectangles [x0, y0, x1, y1], metres, covering bounds minus the free rectangles exactly.
    """
    xs, ys, solid = _solid_grid(free, bounds)
    out: list[Rect] = []
    open_runs: dict[tuple[int, int], int] = {}  # (c0, c1) -> first row
    for i in range(solid.shape[0] + 1):
        runs = set(_runs(solid[i])) if i < solid.shape[0] else set()
        for run in list(open_runs):
            if run not in runs:
                r0 = open_runs.pop(run)
                out.append((xs[run[0]], ys[r0], xs[run[1]], ys[i]))
        for run in runs:
            open_runs.setdefault(run, i)
    return [r for r in out if r[2] - r[0] > 1e-6 and r[3] - r[1] > 1e-6]


Face = tuple[str, float, float, float, int]
"""A vertical wall face: (axis 'x' or 'y', coordinate, lo, hi, normal sign +-1)."""


def wall_faces(free: Sequence[Rect], bounds: Rect) -> list[Face]:
    """The vertical faces between solid and free space, merged along their line.

    Only these faces can ever be seen or hit from free space, so rendering and ray casting use
    them instead of whole wall boxes (fewer, smaller triangles for the tiny renderer).

    Args:
        free: free rectangles.
        bounds: the extent (outside counts as solid).

    Returns:
        Faces ``(axis, c, lo, hi, sign)``: for axis 'x' the face lies on x = c from y = lo to hi, its
        normal pointing to +x (sign 1) or -x (sign -1); likewise for 'y'.
    """
    xs, ys, solid = _solid_grid(free, bounds)
    padded = np.pad(solid, 1, constant_values=True)
    faces: list[Face] = []
    # x-faces: between columns j-1 and j (padded indices j, j+1).
    for j in range(len(xs)):
        left, right = padded[1:-1, j], padded[1:-1, j + 1]
        for sign, mask in ((1, left & ~right), (-1, ~left & right)):
            faces += [("x", xs[j], ys[a], ys[b], sign) for a, b in _runs(mask)]
    for i in range(len(ys)):
        below, above = padded[i, 1:-1], padded[i + 1, 1:-1]
        for sign, mask in ((1, below & ~above), (-1, ~below & above)):
            faces += [("y", ys[i], xs[a], xs[b], sign) for a, b in _runs(mask)]
    return faces


def _faces_obj(faces: Sequence[Face], z0: float, z1: float, boxes: Sequence[Box],
               origin: tuple[float, float] = (0.0, 0.0)) -> str:
    """A Wavefront OBJ of vertical wall faces (z0..z1, front side only) plus whole boxes.

    Vertices are written relative to ``origin`` (x, y), where the body that shows them is placed.
    """
    lines = ["# reasonnav walls"]
    normals = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    lines += [f"vn {a} {b} {c}" for a, b, c in normals]
    lines += ["vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1"]
    quads: list[tuple[int, list[tuple[float, float, float]]]] = []
    for axis, c, lo, hi, sign in faces:
        if axis == "x":
            pts = [(c, lo, z0), (c, hi, z0), (c, hi, z1), (c, lo, z1)]
            n = 1 if sign > 0 else 2
        else:
            pts = [(hi, c, z0), (lo, c, z0), (lo, c, z1), (hi, c, z1)]
            n = 3 if sign > 0 else 4
        if sign < 0:
            pts = [pts[1], pts[0], pts[3], pts[2]]
        quads.append((n, pts))
    for x0, y0, bz0, x1, y1, bz1 in boxes:
        quads += [
            (1, [(x1, y0, bz0), (x1, y1, bz0), (x1, y1, bz1), (x1, y0, bz1)]),
            (2, [(x0, y1, bz0), (x0, y0, bz0), (x0, y0, bz1), (x0, y1, bz1)]),
            (3, [(x1, y1, bz0), (x0, y1, bz0), (x0, y1, bz1), (x1, y1, bz1)]),
            (4, [(x0, y0, bz0), (x1, y0, bz0), (x1, y0, bz1), (x0, y0, bz1)]),
            (6, [(x0, y1, bz0), (x1, y1, bz0), (x1, y0, bz0), (x0, y0, bz0)]),
        ]
    nv = 0
    ox, oy = origin
    for n, quad in quads:
        lines += [f"v {x - ox:.5f} {y - oy:.5f} {z:.5f}" for x, y, z in quad]
        a, b, c, d = nv + 1, nv + 2, nv + 3, nv + 4
        lines.append(f"f {a}/1/{n} {b}/2/{n} {c}/3/{n}")
        lines.append(f"f {a}/1/{n} {c}/3/{n} {d}/4/{n}")
        nv += 4
    return "\n".join(lines) + "\n"


def wall_tiles(faces: Sequence[Face], boxes: Sequence[Box], bounds: Rect,
               tile: float) -> list[tuple[tuple[float, float], list[Face], list[Box]]]:
    """Wall faces and header boxes grouped into square tiles of side ``tile`` metres.

    Faces are cut where they cross a tile border (a corridor's wall runs through many tiles); a box
    goes to the tile holding its centre. Returns (tile centre, faces, boxes) for each tile that holds
    any, so each can be its own body that the render mirror draws only when it is near the camera.
    """
    x0, y0 = bounds[0], bounds[1]
    cells: dict[tuple[int, int], tuple[list[Face], list[Box]]] = {}

    def cell(x: float, y: float) -> tuple[list[Face], list[Box]]:
        key = (int(math.floor((x - x0) / tile)), int(math.floor((y - y0) / tile)))
        return cells.setdefault(key, ([], []))

    for axis, c, lo, hi, sign in faces:
        start = x0 if axis == "y" else y0  # the coordinate that runs along the face
        k0 = int(math.floor((lo - start) / tile))
        k1 = int(math.floor((hi - start) / tile))
        cuts = [lo] + [start + k * tile for k in range(k0 + 1, k1 + 1) if lo < start + k * tile < hi] + [hi]
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            mid = (a + b) / 2.0
            (cell(mid, c) if axis == "y" else cell(c, mid))[0].append((axis, c, a, b, sign))
    for box in boxes:
        cell((box[0] + box[3]) / 2.0, (box[1] + box[4]) / 2.0)[1].append(box)
    return [((x0 + (i + 0.5) * tile, y0 + (j + 0.5) * tile), fs, bs) for (i, j), (fs, bs) in sorted(cells.items())]


def _horizontal_obj(rects: Sequence[Rect], z: float, up: bool) -> str:
    """A Wavefront OBJ of horizontal rectangles at height z, visible from above (up) or below."""
    lines = ["# reasonnav floor/ceiling", f"vn 0 0 {1 if up else -1}", "vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1"]
    for k, (x0, y0, x1, y1) in enumerate(rects):
        pts = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)] if up else [(x0, y0), (x0, y1), (x1, y1), (x1, y0)]
        lines += [f"v {x:.5f} {y:.5f} {z:.5f}" for x, y in pts]
        a = 4 * k
        lines += [f"f {a + 1}/1/1 {a + 2}/2/1 {a + 3}/3/1", f"f {a + 1}/1/1 {a + 3}/3/1 {a + 4}/4/1"]
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class BodyPart:
    """One visual primitive of a person, in the person's frame (x forward, y left, z up from the floor).

    Attributes:
        shape: ``"box"``, ``"sphere"``, ``"cylinder"`` or ``"capsule"``.
        size: box half extents (x, y, z); sphere (radius,); cylinder and capsule (radius, length), metres.
        pos: centre, metres.
        rgba: colour.
        roll: rotation about the x axis, radians (tilts a limb sideways).
        pitch: then about the y axis, radians (swings a limb forward or back).
    """

    shape: str
    size: tuple[float, ...]
    pos: tuple[float, float, float]
    rgba: tuple[float, float, float, float]
    roll: float = 0.0
    pitch: float = 0.0


def person_parts(role: str) -> list[BodyPart]:
    """The visual primitives of a 1.7 m standing person facing +x, dressed for ``role``.

    Legs slightly apart in dark trousers, shoes, a torso (a doctor's knee-length white coat open over a
    blue shirt, a nurse's scrubs top, a patient's knee-length gown), arms hanging at the sides a little
    away from the body, hands, neck, head with dark hair. Proportions: hips 0.88 m, shoulders 1.42 m,
    shoulder width 0.44 m, head 0.21 m.

    Args:
        role: ``doctor``, ``nurse`` or ``patient`` (anything else gets grey clothes).

    Returns:
        The parts, each in the person's frame with the feet on z = 0.
    """
    top = CLOTHES_RGBA.get(role, (0.6, 0.6, 0.6, 1.0))
    legs = TROUSERS_RGBA.get(role, (0.25, 0.25, 0.28, 1.0))
    hip, shoulder = 0.88, 1.42
    leg_len, leg_r, leg_y, splay, stride = hip - 0.06, 0.072, 0.095, math.radians(3.0), math.radians(10.0)
    arm_len, arm_r, arm_y, arm_out, swing = 0.50, 0.045, 0.235, math.radians(8.0), math.radians(6.0)
    parts: list[BodyPart] = []
    for side in (1.0, -1.0):
        # Legs: tops at the hips, feet a little apart sideways (splay) and one ahead of the other (a relaxed
        # stance: the legs make an inverted V seen from the side too).
        step = side * stride
        down = np.array([math.sin(step) * math.cos(splay), side * math.sin(splay), -math.cos(step) * math.cos(splay)])
        top_pt = np.array([0.0, side * leg_y, hip - 0.02])
        c = top_pt + down * leg_len / 2
        foot = top_pt + down * leg_len
        parts.append(BodyPart("cylinder", (leg_r, leg_len), (float(c[0]), float(c[1]), float(c[2])), legs,
                              side * splay, -step))
        parts.append(BodyPart("box", (0.13, 0.055, 0.035), (float(foot[0]) + 0.04, float(foot[1]), 0.035), SHOE_RGBA))
        # Arms: from the shoulder down and slightly outwards, swung opposite to the legs; a hand at the end.
        swing_s = -side * swing
        down = np.array([math.sin(swing_s) * math.cos(arm_out), side * math.sin(arm_out),
                         -math.cos(swing_s) * math.cos(arm_out)])
        top_pt = np.array([0.0, side * arm_y, shoulder - 0.04])
        c = top_pt + down * arm_len / 2
        hand = top_pt + down * (arm_len + arm_r + 0.03)
        parts.append(BodyPart("capsule", (arm_r, arm_len), (float(c[0]), float(c[1]), float(c[2])), top,
                              side * arm_out, -swing_s))
        parts.append(BodyPart("sphere", (0.048,), (float(hand[0]), float(hand[1]), float(hand[2])), SKIN_RGBA))
    # Pelvis in trouser colour, torso from the hips to the shoulders, rounded shoulders.
    parts.append(BodyPart("box", (0.10, 0.17, 0.07), (0.0, 0.0, hip - 0.03), legs))
    if role == "doctor":
        # Knee-length coat with the blue shirt showing down its open front.
        zc0 = 0.52
        parts.append(BodyPart("box", (0.12, 0.20, (shoulder - zc0) / 2), (0.0, 0.0, (shoulder + zc0) / 2), top))
        parts.append(BodyPart("box", (0.005, 0.045, 0.22), (0.122, 0.0, shoulder - 0.24), SHIRT_RGBA))
    elif role == "patient":
        zg = 0.50
        parts.append(BodyPart("box", (0.12, 0.20, (shoulder - zg) / 2), (0.0, 0.0, (shoulder + zg) / 2), top))
    else:
        zs = hip - 0.10
        parts.append(BodyPart("box", (0.115, 0.195, (shoulder - zs) / 2), (0.0, 0.0, (shoulder + zs) / 2), top))
    for side in (1.0, -1.0):
        parts.append(BodyPart("sphere", (0.07,), (0.0, side * 0.19, shoulder - 0.05), top))
    # Neck, head, hair (a sphere set back and up: the face stays skin-coloured).
    head_r = 0.105
    parts.append(BodyPart("cylinder", (0.05, 0.14), (0.0, 0.0, shoulder + 0.05), SKIN_RGBA))
    parts.append(BodyPart("sphere", (head_r,), (0.0, 0.0, NPC_HEIGHT - head_r), SKIN_RGBA))
    parts.append(BodyPart("sphere", (head_r + 0.006,), (-0.03, 0.0, NPC_HEIGHT - head_r + 0.02), HAIR_RGBA))
    assert len(parts) <= MAX_VISUAL_SHAPES
    return parts


def _quat_yaw(yaw: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


@dataclass
class ElevatorDoor:
    """The sliding door of one elevator on one floor.

    Attributes:
        elevator: the floor-plan elevator.
        level: the floor.
        panels: (left, right) body ids, left as seen from the corridor.
        origin: (x, y, yaw) of the door's corridor-side centre; yaw points out of the car.
        panel_button: body id of the call-button panel.
        panel_xy: (x, y) of the call-button panel.
    """

    elevator: Elevator
    level: int
    panels: tuple[int, int]
    origin: tuple[float, float, float]
    panel_button: int
    panel_xy: tuple[float, float]
    open_fraction: float = 0.0


@dataclass
class _FloorBodies:
    level: int
    z: float
    walls: int
    bodies: list[int] = field(default_factory=list)


#: Above this many wall triangles on a floor its walls are drawn as tiles of ``WALL_TILE`` metres (the
#: hospital's 1,094 stay one mesh, so its frames and segmentation ids are as before).
WALL_TILE_TRIANGLES = 4000
WALL_TILE = 16.0

#: Bodies from which the render mirror pays (TinyRenderer costs about 12 us per body held, in view or
#: not: 11 ms against 25 ms per 160x120 frame of an 800-room building; nothing measurable in the
#: 114-body hospital).
CULL_MIN_BODIES = 300


class SimWorld:
    """A floor plan built in pybullet.

    Attributes:
        plan: the floor plan.
        client: the pybullet physics client id.
        labels: body unique id -> detector label ('door', 'room label', 'directions sign', 'person',
            'elevator', 'button panel', 'poster').
        elements: body unique id -> the floor-plan element it shows (Room, Sign, Poster, Npc id,
            Elevator); evaluation only.
        obstacles: level -> body ids the robot collides with (walls, door leaves, people, elevator
            doors, sign poles).
        elevator_doors: (elevator id, level) -> its :class:`ElevatorDoor`.
        npc_bodies: NPC id -> body id.
        people: the :class:`reasonnav.sim.npc.People` driving the NPC bodies, if attached.
        elevators: the :class:`reasonnav.sim.elevator.ElevatorBank` driving the doors, if attached.
        scene_version: counter bumped on every body move; two renders with the same version and
            camera pose give the same pixels (the robot re-uses frames on that basis).
    """

    def __init__(self, plan: FloorPlan, client: int | None = None, gui: bool = False,
                 people: Any | None = None, elevators: Any | None = None, cull_renders: bool | None = None,
                 analytic_planes: bool = True, view_cull: bool = True) -> None:
        """Build the building.

        Args:
            plan: the floor plan.
            client: an existing pybullet client to build into; a new one is connected when None.
            gui: open a pybullet GUI window instead of DIRECT (only when ``client`` is None).
            people: a ``People`` model moving the NPCs (see :meth:`attach`).
            elevators: an ``ElevatorBank`` moving the cars and doors (see :meth:`attach`).
            cull_renders: render camera frames in a second client that holds only the bodies within
                the far plane (:class:`reasonnav.sim.render_mirror.RenderMirror`: the same pixels for
                a cost that does not grow with the building); False renders in the world's client;
                None (default) decides at the first frame: the mirror when the world holds at least
                ``CULL_MIN_BODIES`` bodies (below that it saves nothing and costs a second client's
                memory, about 60 MB in the hospital).
            analytic_planes: draw each floor's floor and ceiling (flat, one colour each) into frames by
                intersecting every pixel's ray with their planes, instead of letting the tiny renderer
                rasterise two quads that span the view (their bodies stay, hidden); the same pixels up
                to depth rounding (see :meth:`render`). False rasterises them like any body. Fixed
                when the world is built.
            view_cull: before each frame, hide (alpha 0) the bodies whose bounding sphere lies outside
                the camera's frustum, in whichever client renders
                (:class:`reasonnav.sim.view_cull.ViewCuller`: the same pixels, fewer triangles for
                the tiny renderer); False draws every body.
        """
        self.plan = plan
        self._own_client = client is None
        self.client = p.connect(p.GUI if gui else p.DIRECT) if client is None else client
        if self.client < 0:
            raise WorldError("cannot connect to pybullet")
        self._tmp = tempfile.TemporaryDirectory(prefix="reasonnav_world_")
        self._dir = Path(self._tmp.name)
        self.labels: dict[int, str] = {}
        self.elements: dict[int, object] = {}
        self.obstacles: dict[int, list[int]] = {}
        self.elevator_doors: dict[tuple[str, int], ElevatorDoor] = {}
        self.npc_bodies: dict[str, int] = {}
        self._npc_level: dict[str, int] = {}
        self._npc_pose: dict[str, tuple[float, float, float, bool]] = {}
        self.people = people
        self.elevators = elevators
        levels = sorted(f.level for f in plan.floors)
        self._z = {lvl: i * plan.floor_height for i, lvl in enumerate(levels)}
        self.bounds = plan_bounds(plan, margin=plan.wall_thickness)
        self._quads: dict[tuple[float, float], int] = {}
        self._textures: dict[str, int] = {}
        self._floors: dict[int, _FloorBodies] = {}
        self._home: dict[int, tuple[tuple[float, ...], tuple[float, ...]]] = {}
        self._body_level: dict[int, int] = {}
        self._active: int | None = None
        #: Bumped whenever a body moves: equal versions and camera poses render identical frames.
        self.scene_version = 0
        #: The render-only client with the bodies near the camera (None: render in ``client``).
        self.mirror: RenderMirror | None = RenderMirror(self.client) if cull_renders is not False and not gui else None
        self._cull_auto = cull_renders is None
        self.analytic_planes = analytic_planes and not gui
        #: level -> [(body, plane z, bounds)] of its floor and ceiling quads.
        self._planes: dict[int, list[tuple[int, float, Rect]]] = {}
        #: plane body -> its shaded RGB, learnt from one probe render (see :meth:`_plane_colour`).
        self._plane_rgb: dict[int, np.ndarray] = {}
        self._plane_src: dict[int, tuple[str, list[float]]] = {}
        #: wall tile body -> its floor's walls body (see ``WALL_TILE_TRIANGLES``); frames show one id.
        self._wall_tiles: dict[int, int] = {}
        self._seg_lut: np.ndarray | None = None
        #: visual shape id -> bounding radius about its body's origin (the view culler's spheres).
        self._shape_radius: dict[int, float] = {}
        #: Hides the world client's bodies outside the camera's view (None: off or not built yet).
        self.culler: ViewCuller | None = ViewCuller(self.client) if view_cull and not gui else None
        if self.mirror is not None:
            self.mirror.view_cull = self.culler is not None
        p.setGravity(0, 0, 0, physicsClientId=self.client)
        for floor in plan.floors:
            self._build_floor(floor.level)
        if self._wall_tiles:  # segmentation: every tile of a floor's walls shows as its walls body
            self._seg_lut = np.arange(max(self._wall_tiles) + 1, dtype=np.int32)
            for tile, walls in self._wall_tiles.items():
                self._seg_lut[tile] = walls

    # -- public ---------------------------------------------------------------------------
    @property
    def levels(self) -> list[int]:
        """Floor levels, bottom first."""
        return sorted(self._z)

    def floor_z(self, level: int) -> float:
        """Height of floor ``level``'s walking surface, metres."""
        try:
            return self._z[level]
        except KeyError:
            raise WorldError(f"no floor {level} in world {self.plan.name!r} (floors: {self.levels})") from None

    def level_at_z(self, z: float) -> int:
        """The floor whose walking surface is nearest below height ``z``."""
        best = self.levels[0]
        for lvl in self.levels:
            if self._z[lvl] <= z + 1e-6:
                best = lvl
        return best

    def is_free(self, x: float, y: float, level: int, clearance: float = 0.0) -> bool:
        """Whether a disc of radius ``clearance`` at (x, y) lies in the floor's free space (doors open)."""
        rects = free_rects(self.plan, level)
        # Sample the disc boundary and centre: the union of rectangles is not convex.
        pts = [(x, y)] + [(x + clearance * math.cos(a), y + clearance * math.sin(a))
                          for a in np.linspace(0, 2 * math.pi, 16, endpoint=False)] if clearance > 0 else [(x, y)]
        return all(any(r[0] <= px <= r[2] and r[1] <= py <= r[3] for r in rects) for px, py in pts)

    def attach(self, people: Any | None = None, elevators: Any | None = None) -> None:
        """Attach the models that drive NPCs and elevators (either may be None to keep the current one)."""
        if people is not None:
            self.people = people
        if elevators is not None:
            self.elevators = elevators

    def update(self, now: float) -> None:
        """Advance NPCs and elevators to robot time ``now`` and move their bodies.

        Args:
            now: robot-clock seconds.
        """
        if self.people is not None:
            self.people.update(now)
            for lvl in self.levels:
                for st in self.people.at_floor(lvl):
                    self._place_npc(str(st.id), lvl, float(st.pos[0]), float(st.pos[1]), float(st.yaw),
                                    bool(st.present))
        if self.elevators is not None:
            self.elevators.update(now)
            for eid, lvl in self.elevator_doors:
                car = self.elevators.car(eid)
                frac = float(car.door_open_fraction) if int(car.floor) == lvl else 0.0
                self.set_elevator_door(eid, lvl, frac)

    def set_elevator_door(self, eid: str, level: int, fraction: float) -> None:
        """Slide one elevator door to ``fraction`` open (0 closed .. 1 open)."""
        door = self.elevator_doors.get((eid, level))
        if door is None:
            raise WorldError(f"no elevator door {eid!r} on floor {level}")
        fraction = float(np.clip(fraction, 0.0, 1.0))
        if abs(fraction - door.open_fraction) < 1e-4:
            return
        door.open_fraction = fraction
        x, y, yaw = door.origin
        w = door.elevator.door.width
        t = self.plan.wall_thickness
        z = self.floor_z(level) + DOOR_HEIGHT / 2.0
        ux, uy = -math.sin(yaw), math.cos(yaw)  # along the wall, to the corridor viewer's right
        nx, ny = math.cos(yaw), math.sin(yaw)
        for side, body in ((-1.0, door.panels[0]), (1.0, door.panels[1])):
            along = side * (w / 4.0 + fraction * w / 2.0)
            px = x - nx * t / 2.0 + ux * along
            py = y - ny * t / 2.0 + uy * along
            self._move(body, (px, py, z), _quat_yaw(yaw))

    def render(self, world_T_cam: np.ndarray, width: int, height: int, hfov: float,
               near: float = 0.05, far: float = 40.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Render one pinhole camera image with the tiny renderer.

        Args:
            world_T_cam: 4x4 optical camera pose (x right, y down, z forward) in the world.
            width: pixels.
            height: pixels.
            hfov: horizontal field of view, radians.
            near: near clip plane, metres.
            far: far clip plane, metres.

        Returns:
            (rgb HxWx3 uint8, depth HxW float32 metres along the optical axis with inf for no hit,
            segmentation HxW int32 body unique ids with -1 for background).
        """
        if width <= 0 or height <= 0 or not 0.0 < hfov < math.pi:
            raise WorldError(f"render: bad camera {width}x{height}, hfov {hfov} rad")
        eye = world_T_cam[:3, 3]
        fwd = world_T_cam[:3, 2]
        up = -world_T_cam[:3, 1]
        view = p.computeViewMatrix(eye.tolist(), (eye + fwd).tolist(), up.tolist())
        vfov = 2.0 * math.degrees(math.atan(math.tan(hfov / 2.0) * height / width))
        proj = p.computeProjectionMatrixFOV(vfov, width / height, near, far)
        target = self.client
        if self._cull_auto and self.mirror is not None:
            self._cull_auto = False
            if len(self.mirror.bodies) < CULL_MIN_BODIES:
                self.mirror.close()
                self.mirror = None
        if self.mirror is not None:
            self.mirror.far = far
            self.mirror.sync(eye)
            target = self.mirror.client
            if self.mirror.culler is not None:
                self.mirror.culler.apply(world_T_cam, hfov, math.radians(vfov), near, far)
        elif self.culler is not None:
            self.culler.apply(world_T_cam, hfov, math.radians(vfov), near, far)
        planes = self._planes_in_place() if self.analytic_planes else []
        _, _, rgba, zbuf, seg = p.getCameraImage(
            width, height, view, proj, renderer=p.ER_TINY_RENDERER, shadow=0,
            lightDirection=list(LIGHT_DIRECTION), lightAmbientCoeff=LIGHT_AMBIENT,
            lightDiffuseCoeff=LIGHT_DIFFUSE, lightSpecularCoeff=0.0, physicsClientId=target)
        rgb = np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))[:, :, :3].copy()
        zb = np.array(np.reshape(np.asarray(zbuf, dtype=np.float32), (height, width)))  # own, writable
        # Body ids in the low 24 bits (link bits above; -1 background), in int32 and in place: a
        # 960x720 frame's int64 temporaries were part of an episode's peak memory.
        seg = np.array(np.reshape(np.asarray(seg, dtype=np.int32), (height, width)))
        background = seg < 0
        seg &= (1 << 24) - 1
        seg[background] = -1
        if self.mirror is not None:
            seg = self.mirror.segmentation_to_world(seg)
        if self._seg_lut is not None:
            # Wall tiles meet edge to edge, and which one a pixel on a shared edge shows depends on
            # the order the client holds them in (the mirror's differs): both are the same wall.
            tiles = (seg >= 0) & (seg < len(self._seg_lut))
            seg[tiles] = self._seg_lut[seg[tiles]]
        if planes:
            self._draw_planes(planes, world_T_cam, hfov, near, far, rgb, zb, seg)
        depth = np.float32(far - near) * zb
        np.subtract(np.float32(far), depth, out=depth)
        np.divide(np.float32(far * near), depth, out=depth)
        depth[zb >= 1.0 - 1e-7] = np.inf
        return rgb, depth, seg

    def _planes_in_place(self) -> list[tuple[int, float, Rect]]:
        """The floor and ceiling quads of the floors in place (the active one, or all when none is)."""
        if self._active is not None:
            return self._planes.get(self._active, [])
        return [q for level in self.levels for q in self._planes.get(level, [])]

    def _plane_colour(self, body: int, z_plane: float, up: bool) -> np.ndarray:
        """The shaded RGB of a flat, untextured quad (one colour: a directional light, no specular).

        Learnt once from a probe render of the same shape and colour alone in a scratch client, so it
        is exactly what the tiny renderer gives the quad in the world.
        """
        colour = self._plane_rgb.get(body)
        if colour is not None:
            return colour
        path, rgba = self._plane_src[body]
        x0, y0, x1, y1 = self.bounds
        cx, cy = (x0 + x1) / 2.0, (y0 + y1) / 2.0
        probe = p.connect(p.DIRECT)
        try:
            vis = p.createVisualShape(p.GEOM_MESH, fileName=path, rgbaColor=rgba, physicsClientId=probe)
            p.createMultiBody(0, -1, vis, physicsClientId=probe)
            eye_z = z_plane + (1.0 if up else -1.0)
            view = p.computeViewMatrix([cx, cy, eye_z], [cx, cy, z_plane], [1.0, 0.0, 0.0])
            proj = p.computeProjectionMatrixFOV(30.0, 1.0, 0.05, 40.0)
            _, _, px, _, pseg = p.getCameraImage(
                8, 8, view, proj, renderer=p.ER_TINY_RENDERER, shadow=0, lightDirection=list(LIGHT_DIRECTION),
                lightAmbientCoeff=LIGHT_AMBIENT, lightDiffuseCoeff=LIGHT_DIFFUSE, lightSpecularCoeff=0.0,
                physicsClientId=probe)
        finally:
            p.disconnect(physicsClientId=probe)
        if int(np.reshape(np.asarray(pseg), (8, 8))[4, 4]) < 0:
            raise WorldError(f"render: could not learn the colour of plane body {body}")
        colour = np.reshape(np.asarray(px, dtype=np.uint8), (8, 8, 4))[4, 4, :3].copy()
        self._plane_rgb[body] = colour
        return colour

    def _draw_planes(self, planes: list[tuple[int, float, Rect]], world_T_cam: np.ndarray, hfov: float,
                     near: float, far: float, rgb: np.ndarray, zb: np.ndarray, seg: np.ndarray) -> None:
        """Draw the floor and ceiling quads into a frame rendered without them, in place.

        Each pixel's ray is intersected with the nearest plane below the camera (looking down) or
        above it (looking up); where the hit lies inside the quad and the far plane and is nearer
        than what the renderer drew (a strict z-test, as the renderer's), the pixel gets the quad's
        colour, body id and z-buffer value, as if the quad had been rasterised after every other body.
        """
        h, w = seg.shape
        eye = world_T_cam[:3, 3]
        fx = (w / 2.0) / math.tan(hfov / 2.0)
        # The camera ray of each pixel (optical frame, z = 1), in world axes, sampled where the tiny
        # renderer samples: half a pixel left of and below the centre (fitted against its depth, to
        # z-buffer rounding, with a rolled camera; without roll the column does not move the depth).
        cols = (np.arange(w) - 0.5 - (w - 1) / 2.0) / fx
        rows = (np.arange(h) + 0.5 - (h - 1) / 2.0) / fx
        R = world_T_cam[:3, :3]
        level_camera = R[2, 0] == 0.0  # no roll: a ray's height gain, hence its plane depth, is per row
        below = [q for q in planes if q[1] < eye[2]]
        above = [q for q in planes if q[1] > eye[2]]
        flat_rgb, flat_seg, flat_zb = rgb.reshape(-1, 3), seg.ravel(), zb.ravel()
        for group, sign in ((below, -1.0), (above, 1.0)):
            if not group:
                continue
            body, zp, (x0, y0, x1, y1) = (max if sign < 0 else min)(group, key=lambda q: q[1])
            if level_camera:
                dz = R[2, 1] * rows + R[2, 2]  # per row
                ok_row = dz * sign > 1e-12
                with np.errstate(divide="ignore", invalid="ignore"):
                    t = np.where(ok_row, (zp - eye[2]) / np.where(ok_row, dz, 1.0), np.inf)
                ok_row &= (t >= near) & (t <= far)
                if not ok_row.any():
                    continue
                # Where along each row the rays meet the plane: linear in the column, so a row whose two
                # end hits lie inside the quad lies inside it whole; only the others are checked per pixel.
                ends = cols[[0, -1]]
                ex = eye[0] + t[:, None] * (R[0, 0] * ends[None, :] + R[0, 1] * rows[:, None] + R[0, 2])
                ey = eye[1] + t[:, None] * (R[1, 0] * ends[None, :] + R[1, 1] * rows[:, None] + R[1, 2])
                inside = ((ex >= x0) & (ex <= x1) & (ey >= y0) & (ey <= y1)).all(axis=1)
                zq_row = np.where(ok_row, (far - far * near / np.where(ok_row, t, 1.0)) / (far - near),
                                  2.0).astype(np.float32)
                sel = zq_row[:, None] < zb  # the z-test (invalid rows carry 2.0, never nearer)
                partial = np.flatnonzero(ok_row & ~inside)
                if partial.size:
                    tp = t[partial, None]
                    hx = eye[0] + tp * (R[0, 0] * cols[None, :] + R[0, 1] * rows[partial, None] + R[0, 2])
                    hy = eye[1] + tp * (R[1, 0] * cols[None, :] + R[1, 1] * rows[partial, None] + R[1, 2])
                    sel[partial] &= (hx >= x0) & (hx <= x1) & (hy >= y0) & (hy <= y1)
                idx = np.flatnonzero(sel)
                zq = np.broadcast_to(zq_row[:, None], (h, w)).ravel()[idx]
            else:  # a rolled camera: every pixel on its own
                d = [R[k, 0] * cols[None, :] + R[k, 1] * rows[:, None] + R[k, 2] for k in range(3)]
                sel = d[2] * sign > 1e-12
                with np.errstate(divide="ignore", invalid="ignore"):
                    t = np.where(sel, (zp - eye[2]) / d[2], np.inf)
                hx, hy = eye[0] + t * d[0], eye[1] + t * d[1]
                sel &= (t >= near) & (t <= far) & (hx >= x0) & (hx <= x1) & (hy >= y0) & (hy <= y1)
                if not sel.any():
                    continue
                zq = ((far - far * near / t[sel]) / (far - near)).astype(np.float32)
                idx = np.flatnonzero(sel)
                nearer = zq < flat_zb[idx]
                idx, zq = idx[nearer], zq[nearer]
            if idx.size:
                flat_rgb[idx] = self._plane_colour(body, zp, up=sign < 0)
                flat_seg[idx] = body
                flat_zb[idx] = zq

    def close(self) -> None:
        """Disconnect the client (if this world opened it) and remove the temporary mesh files."""
        if self.mirror is not None:
            self.mirror.close()
            self.mirror = None
        if self._own_client and self.client >= 0:
            try:
                p.disconnect(physicsClientId=self.client)
            except p.error:
                pass
            self.client = -1
        self._tmp.cleanup()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown: best effort
            pass

    # -- building ---------------------------------------------------------------------------
    def _body(self, visual: int, collision: int = -1, pos: Sequence[float] = (0, 0, 0), yaw: float = 0.0,
              label: str | None = None, element: object | None = None, level: int | None = None,
              mirrored: bool = True) -> int:
        body = p.createMultiBody(0, collision, visual, basePosition=list(pos), baseOrientation=_quat_yaw(yaw),
                                 physicsClientId=self.client)
        if self.mirror is not None and visual >= 0 and mirrored:
            self.mirror.body(body, visual)
        if self.culler is not None and visual >= 0 and mirrored:
            self.culler.register(body, tuple(pos), self._shape_radius.get(visual, math.inf))
        if label is not None:
            self.labels[body] = label
        if element is not None:
            self.elements[body] = element
        if level is not None:
            self._floors[level].bodies.append(body)
            self._home[body] = (tuple(pos), _quat_yaw(yaw))
            self._body_level[body] = level
            if collision >= 0:
                self.obstacles[level].append(body)
            if self._offset(level):
                self._move(body, pos, _quat_yaw(yaw))
        return body

    def visual_shape(self, shape_type: int, **kwargs: Any) -> int:
        """``pybullet.createVisualShape`` in the world's client, remembered for the render mirror."""
        kwargs.pop("physicsClientId", None)
        sid = p.createVisualShape(shape_type, physicsClientId=self.client, **kwargs)
        if sid >= 0 and (self.mirror is not None or self.culler is not None):
            kw = dict(kwargs, shapeType=shape_type)
            self._shape_radius[sid] = recipe_radius(False, kw)
            if self.mirror is not None:
                self.mirror.shape(sid, ShapeRecipe(False, kw, self._shape_radius[sid]))
        return sid

    def visual_shape_array(self, **kwargs: Any) -> int:
        """``pybullet.createVisualShapeArray`` in the world's client, remembered for the render mirror."""
        kwargs.pop("physicsClientId", None)
        sid = p.createVisualShapeArray(physicsClientId=self.client, **kwargs)
        if sid >= 0 and (self.mirror is not None or self.culler is not None):
            self._shape_radius[sid] = recipe_radius(True, kwargs)
            if self.mirror is not None:
                self.mirror.shape(sid, ShapeRecipe(True, kwargs, self._shape_radius[sid]))
        return sid

    def track_body(self, body: int, visual: int) -> None:
        """A body made outside the world (the robot's) that moves on its own: drawn at its current pose.

        Its visual shape must come from :meth:`visual_shape`.
        """
        if self.mirror is not None:
            self.mirror.body(body, visual, tracked=True)

    def _offset(self, level: int) -> float:
        """X shift of a floor's bodies: 0 when it is rendered, far away when parked."""
        if self._active is None or level == self._active:
            return 0.0
        return PARK_DX * (1 + self.levels.index(level))

    def _move(self, body: int, pos: Sequence[float], orn: Sequence[float]) -> None:
        """Put a body at its home pose (plus its floor's parking shift) and remember the pose."""
        self._home[body] = (tuple(pos), tuple(orn))
        self.scene_version += 1
        dx = self._offset(self._body_level[body])
        p.resetBasePositionAndOrientation(body, (pos[0] + dx, pos[1], pos[2]), orn, physicsClientId=self.client)
        if self.mirror is not None:
            self.mirror.moved(body, (pos[0] + dx, pos[1], pos[2]), tuple(orn))
        if self.culler is not None:
            self.culler.moved(body, (pos[0] + dx, pos[1], pos[2]))

    def set_active_level(self, level: int | None) -> None:
        """Render only floor ``level`` (others are parked far away); None puts every floor in place.

        Collision and lidar use the active floor; the robot calls this when it changes floor.
        """
        if level is not None:
            self.floor_z(level)
        if level == self._active:
            return
        self._active = level
        for fb in self._floors.values():
            for body in fb.bodies:
                pos, orn = self._home[body]
                self._move(body, pos, orn)

    @property
    def active_level(self) -> int | None:
        """The floor being rendered (None: all floors in place)."""
        return self._active

    def _boxes(self, boxes: Sequence[tuple[Sequence[float], Sequence[float], Sequence[float]]],
               collide: Sequence[bool] | None = None) -> tuple[int, int]:
        """Visual (and collision) shape arrays of boxes given as (centre, half extents, rgba)."""
        vis = self.visual_shape_array(
            shapeTypes=[p.GEOM_BOX] * len(boxes), halfExtents=[list(b[1]) for b in boxes],
            visualFramePositions=[list(b[0]) for b in boxes], rgbaColors=[list(b[2]) for b in boxes],
            physicsClientId=self.client)
        col = -1
        if collide is not None and any(collide):
            sel = [b for b, c in zip(boxes, collide, strict=True) if c]
            col = p.createCollisionShapeArray(
                shapeTypes=[p.GEOM_BOX] * len(sel), halfExtents=[list(b[1]) for b in sel],
                collisionFramePositions=[list(b[0]) for b in sel], physicsClientId=self.client)
        return vis, col

    def _texture(self, key: str, image: np.ndarray) -> int:
        if key not in self._textures:
            path = textures.save_texture(image, self._dir / f"tex_{len(self._textures)}.bmp")
            self._textures[key] = p.loadTexture(str(path), physicsClientId=self.client)
            if self.mirror is not None:
                self.mirror.texture(self._textures[key], str(path))
        return self._textures[key]

    def _quad(self, width: float, height: float) -> int:
        key = (round(width, 4), round(height, 4))
        if key not in self._quads:
            path = textures.write_quad_obj(self._dir / f"quad_{len(self._quads)}.obj", width, height)
            self._quads[key] = self.visual_shape(p.GEOM_MESH, fileName=str(path), physicsClientId=self.client)
        return self._quads[key]

    def _plate(self, image: np.ndarray, key: str, width: float, height: float, pos: Sequence[float], yaw: float,
               label: str, element: object, level: int) -> int:
        body = self._body(self._quad(width, height), -1, pos, yaw, label, element, level)
        tex = self._texture(key, image)
        p.changeVisualShape(body, -1, textureUniqueId=tex, rgbaColor=[1, 1, 1, 1], physicsClientId=self.client)
        if self.mirror is not None:
            self.mirror.set_texture(body, tex)
        return body

    def _build_floor(self, level: int) -> None:
        plan = self.plan
        z = self._z[level]
        floor = plan.floor(level)
        t = plan.wall_thickness
        wh = plan.wall_height
        self.obstacles[level] = []
        free = free_rects(plan, level)
        faces = wall_faces(free, self.bounds)
        boxes: list[Box] = []
        # Headers above doorways.
        for rect, door in [(r.rect, r.door) for r in floor.rooms] + [
                (e.rect, e.door) for e in plan.elevators if level in e.floors]:
            g = door_gap(rect, door, t)
            boxes.append((g[0], g[1], z + DOOR_HEIGHT, g[2], g[3], z + wh))
        obj = self._dir / f"walls_{level}.obj"
        obj.write_text(_faces_obj(faces, z, z + wh, boxes))
        col = p.createCollisionShape(p.GEOM_MESH, fileName=str(obj), flags=p.GEOM_FORCE_CONCAVE_TRIMESH,
                                     physicsClientId=self.client)
        self._floors[level] = _FloorBodies(level, z, -1, [])
        if 2 * (len(faces) + 5 * len(boxes)) <= WALL_TILE_TRIANGLES:
            vis = self.visual_shape(p.GEOM_MESH, fileName=str(obj), rgbaColor=list(WALL_RGBA),
                                      physicsClientId=self.client)
            walls = self._body(vis, col, (0.0, 0.0, 0.0), level=level)
        else:
            # A large floor: one collision mesh for the lidar and collisions, and the walls drawn as tiles
            # the render mirror keeps only near the camera (the tiny renderer pays for every triangle of
            # every body it holds: 20,872 wall triangles were 2.9 ms of each 800-room frame).
            walls = self._body(-1, col, (0.0, 0.0, 0.0), level=level)
            # Without a visual shape the renderer would draw the collision mesh itself: hide it.
            p.changeVisualShape(walls, -1, rgbaColor=[1.0, 1.0, 1.0, 0.0], physicsClientId=self.client)
            for k, (centre, tfaces, tboxes) in enumerate(wall_tiles(faces, boxes, self.bounds, WALL_TILE)):
                tobj = self._dir / f"walls_{level}_{k}.obj"
                tobj.write_text(_faces_obj(tfaces, z, z + wh, tboxes, origin=centre))
                tvis = self.visual_shape(p.GEOM_MESH, fileName=str(tobj), rgbaColor=list(WALL_RGBA),
                                         physicsClientId=self.client)
                tile_body = self._body(tvis, -1, (centre[0], centre[1], 0.0), level=level)
                self._wall_tiles[tile_body] = walls
        self._floors[level].walls = walls
        # Floor and ceiling as single quads (visual only: the base is kinematic and the lidar planar); the
        # ceiling sits under the next floor's walking surface, so storeys never see each other.
        # One quad each: the tiny renderer's cost grows with the number of triangles crossing the view.
        tiles = [self.bounds]
        for name, zz, up, rgba in (("floor", z, True, FLOOR_RGBA), ("ceiling", z + wh, False, CEILING_RGBA)):
            path = self._dir / f"{name}_{level}.obj"
            path.write_text(_horizontal_obj(tiles, zz, up))
            vis = self.visual_shape(p.GEOM_MESH, fileName=str(path), rgbaColor=list(rgba),
                                      physicsClientId=self.client)
            body = self._body(vis, -1, (0.0, 0.0, 0.0), level=level, mirrored=not self.analytic_planes)
            if self.analytic_planes:  # drawn by render, not rasterised: hidden (the renderer skips alpha 0)
                p.changeVisualShape(body, -1, rgbaColor=[*rgba[:3], 0.0], physicsClientId=self.client)
            self._planes.setdefault(level, []).append((body, zz, self.bounds))
            self._plane_src[body] = (str(path), list(rgba))
        for room in floor.rooms:
            self._build_door(room, level)
        for sign in floor.signs:
            self._build_sign(sign, level)
        for poster in floor.posters:
            self._build_poster(poster, level)
        for npc in floor.npcs:
            self._build_npc(npc, level)
        for e in plan.elevators:
            if level in e.floors:
                self._build_elevator(e, level)

    def _build_door(self, room: Room, level: int) -> None:
        x, y, yaw = door_outside(room.rect, room.door, self.plan.wall_thickness)
        z = self._z[level]
        w = room.door.width
        t = self.plan.wall_thickness
        fw, fd = 0.08, 0.04  # frame member width and depth, metres
        leaf = w - 0.06
        # Local frame: x out of the room into the corridor, y to the corridor viewer's right, z up.
        parts = [
            ((fd / 2, -(w / 2 + fw / 2), DOOR_HEIGHT / 2), (fd / 2, fw / 2, DOOR_HEIGHT / 2), DOOR_FRAME_RGBA),
            ((fd / 2, w / 2 + fw / 2, DOOR_HEIGHT / 2), (fd / 2, fw / 2, DOOR_HEIGHT / 2), DOOR_FRAME_RGBA),
            ((fd / 2, 0.0, DOOR_HEIGHT + fw / 2), (fd / 2, w / 2 + fw, fw / 2), DOOR_FRAME_RGBA),
            # The open leaf, hinged at the far side of the gap, swung 90 degrees into the room.
            ((-t - leaf / 2, w / 2 - 0.03, (DOOR_HEIGHT - 0.02) / 2), (leaf / 2, 0.02, (DOOR_HEIGHT - 0.02) / 2),
             DOOR_LEAF_RGBA),
        ]
        vis, col = self._boxes(parts, collide=[False, False, False, True])
        self._body(vis, col, (x, y, z), yaw, LABEL_DOOR, room, level)
        text = room.label_text
        if text:
            side = 1.0 if room.label_side == "right" else -1.0
            along = side * (w / 2 + fw + 0.12 + textures.LABEL_SIZE[0] / 2)
            px = x + PLATE_OFFSET * math.cos(yaw) - along * math.sin(yaw)
            py = y + PLATE_OFFSET * math.sin(yaw) + along * math.cos(yaw)
            self._plate(textures.label_texture(text), f"label:{text}", *textures.LABEL_SIZE, (px, py, z + LABEL_HEIGHT),
                        yaw, LABEL_ROOM_LABEL, room, level)

    def _wall_behind(self, x: float, y: float, yaw: float, level: int, reach: float = 0.4) -> float | None:
        """Distance to the wall behind a plate facing ``yaw`` at (x, y), if within ``reach`` metres."""
        rects = free_rects(self.plan, level)
        for k in range(1, int(reach / 0.01) + 1):
            d = k * 0.01
            px, py = x - d * math.cos(yaw), y - d * math.sin(yaw)
            if not any(r[0] <= px <= r[2] and r[1] <= py <= r[3] for r in rects):
                return d
        return None

    def _mounted_plate(self, image: np.ndarray, key: str, w: float, h: float, pos: Sequence[float], height: float,
                       facing_deg: float, label: str, element: object, level: int) -> int:
        yaw = math.radians(facing_deg)
        z = self._z[level]
        x, y = pos
        plate = self._plate(image, key, w, h, (x, y, z + height), yaw, label, element, level)
        back = 0.012
        parts: list[tuple[Sequence[float], Sequence[float], Sequence[float]]] = [
            ((-back / 2 - 0.002, 0.0, 0.0), (back / 2, w / 2 + 0.01, h / 2 + 0.01), BACKING_RGBA)]
        collide = [False]
        dist = self._wall_behind(x, y, yaw, level)
        if dist is not None and dist > back + 0.005:
            arm = dist - back
            parts.append(((-back - arm / 2, 0.0, 0.0), (arm / 2, 0.02, 0.02), BACKING_RGBA))
            collide.append(False)
        elif dist is None:
            pole_h = height - h / 2
            parts.append(((-back - 0.03, 0.0, -h / 2 - pole_h / 2), (0.025, 0.025, pole_h / 2), STEEL_RGBA))
            collide.append(True)
        vis, col = self._boxes(parts, collide)
        self._body(vis, col, (x, y, z + height), yaw, level=level)
        return plate

    def _build_sign(self, sign: Sign, level: int) -> None:
        img = textures.sign_texture(sign.rows)
        key = "sign:" + "|".join(f"{r.arrow}:{r.text}" for r in sign.rows)
        self._mounted_plate(img, key, textures.SIGN_WIDTH, textures.sign_height(len(sign.rows)), sign.pos,
                            sign.height, sign.facing, LABEL_SIGN, sign, level)

    def _build_poster(self, poster: Poster, level: int) -> None:
        img = textures.poster_texture(poster.text, poster.size)
        self._mounted_plate(img, f"poster:{poster.text}:{poster.size}", poster.size[0], poster.size[1], poster.pos,
                            poster.height, poster.facing, LABEL_POSTER, poster, level)

    def _build_npc(self, npc: Npc, level: int) -> None:
        # One body (one segmentation id, one 'person' registry entry) with a visual shape array for the
        # silhouette and a plain cylinder for collision (lidar, robot contact).
        parts = person_parts(npc.role)
        kinds = {"box": p.GEOM_BOX, "sphere": p.GEOM_SPHERE, "cylinder": p.GEOM_CYLINDER, "capsule": p.GEOM_CAPSULE}
        vis = self.visual_shape_array(
            shapeTypes=[kinds[q.shape] for q in parts],
            radii=[q.size[0] if q.shape != "box" else 0.0 for q in parts],
            lengths=[q.size[1] if q.shape in ("cylinder", "capsule") else 0.0 for q in parts],
            halfExtents=[list(q.size) if q.shape == "box" else [0.0, 0.0, 0.0] for q in parts],
            visualFramePositions=[list(q.pos) for q in parts],
            visualFrameOrientations=[list(p.getQuaternionFromEuler([q.roll, q.pitch, 0.0])) for q in parts],
            rgbaColors=[list(q.rgba) for q in parts],
            physicsClientId=self.client)
        col = p.createCollisionShape(p.GEOM_CYLINDER, radius=NPC_RADIUS, height=NPC_HEIGHT,
                                     collisionFramePosition=[0, 0, NPC_HEIGHT / 2], physicsClientId=self.client)
        body = self._body(vis, col, (npc.pos[0], npc.pos[1], self._z[level]), math.radians(npc.yaw), LABEL_PERSON,
                          npc.id, level)
        self.npc_bodies[npc.id] = body
        self._npc_level[npc.id] = level
        self._npc_pose[npc.id] = (npc.pos[0], npc.pos[1], math.radians(npc.yaw), True)

    def _place_npc(self, nid: str, level: int, x: float, y: float, yaw: float, present: bool) -> None:
        body = self.npc_bodies.get(nid)
        if body is None:
            return
        pose = (x, y, yaw, present)
        if self._npc_pose.get(nid) == pose and self._npc_level.get(nid) == level:
            return
        old = self._npc_level.get(nid)
        if old != level:
            if old is not None and body in self.obstacles.get(old, []):
                self.obstacles[old].remove(body)
            self.obstacles[level].append(body)
            self._npc_level[nid] = level
        self._npc_pose[nid] = pose
        self._body_level[body] = level
        z = self._z[level] if present else HIDDEN_Z
        self._move(body, (x, y, z), _quat_yaw(yaw))

    def place_npc(self, nid: str, x: float, y: float, yaw: float, present: bool = True,
                  level: int | None = None) -> None:
        """Put NPC ``nid``'s body at (x, y) facing ``yaw`` (or hide it), e.g. to stage a scene.

        An attached ``People`` model overrides this pose on the next :meth:`update`.

        Args:
            nid: NPC id.
            x: metres (map frame).
            y: metres.
            yaw: facing, radians CCW from East.
            present: False hides the body (parked under the building).
            level: floor; None keeps its current floor.

        Raises:
            WorldError: no such NPC or floor.
        """
        if nid not in self.npc_bodies:
            raise WorldError(f"no NPC {nid!r} in world {self.plan.name!r} (NPCs: {sorted(self.npc_bodies)})")
        lvl = self._npc_level[nid] if level is None else level
        self.floor_z(lvl)
        self._place_npc(nid, lvl, float(x), float(y), float(yaw), bool(present))

    def npc_present(self, nid: str) -> bool:
        """Whether NPC ``nid`` is in the scene (not walked away)."""
        pose = self._npc_pose.get(nid)
        return bool(pose and pose[3])

    def npc_pose(self, nid: str) -> tuple[int, float, float, float] | None:
        """(level, x, y, yaw) of a present NPC body, None when absent."""
        pose = self._npc_pose.get(nid)
        if not pose or not pose[3]:
            return None
        return (self._npc_level[nid], pose[0], pose[1], pose[2])

    def _build_elevator(self, e: Elevator, level: int) -> None:
        t = self.plan.wall_thickness
        x, y, yaw = door_outside(e.rect, e.door, t)
        z = self._z[level]
        w = e.door.width
        fw, fd = 0.10, 0.03
        frame = [
            ((fd / 2, -(w / 2 + fw / 2), DOOR_HEIGHT / 2), (fd / 2, fw / 2, DOOR_HEIGHT / 2), STEEL_RGBA),
            ((fd / 2, w / 2 + fw / 2, DOOR_HEIGHT / 2), (fd / 2, fw / 2, DOOR_HEIGHT / 2), STEEL_RGBA),
            ((fd / 2, 0.0, DOOR_HEIGHT + fw / 2), (fd / 2, w / 2 + fw, fw / 2), STEEL_RGBA),
        ]
        vis, _ = self._boxes(frame)
        self._body(vis, -1, (x, y, z), yaw, LABEL_ELEVATOR, e, level)
        panels = []
        for _ in range(2):
            pv = self.visual_shape(p.GEOM_BOX, halfExtents=[0.025, w / 4 + 0.01, DOOR_HEIGHT / 2],
                                     rgbaColor=list(ELEVATOR_DOOR_RGBA), physicsClientId=self.client)
            pc = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.025, w / 4 + 0.01, DOOR_HEIGHT / 2],
                                        physicsClientId=self.client)
            panels.append(self._body(pv, pc, (x, y, z), yaw, LABEL_ELEVATOR, e, level))
        along = PANEL_OFFSET
        px = x + PLATE_OFFSET * math.cos(yaw) - along * math.sin(yaw)
        py = y + PLATE_OFFSET * math.sin(yaw) + along * math.cos(yaw)
        button = self._plate(textures.button_panel_texture(), "button_panel", *textures.BUTTON_PANEL_SIZE,
                             (px, py, z + PANEL_HEIGHT), yaw, LABEL_BUTTON_PANEL, e, level)
        self.elevator_doors[(e.id, level)] = ElevatorDoor(e, level, (panels[0], panels[1]), (x, y, yaw), button,
                                                          (px, py), open_fraction=-1.0)
        self.set_elevator_door(e.id, level, 0.0)


__all__ = [
    "SimWorld",
    "WorldError",
    "ElevatorDoor",
    "BodyPart",
    "person_parts",
    "free_rects",
    "wall_rects",
]
