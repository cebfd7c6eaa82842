"""Geometry derived from a floor plan: doorway rectangles and the true free-space raster.

This is the simulator's ground truth (used to build walls, to place NPC routes, to compute the
shortest path for SPL, and by tests to score the robot's own map). The agent never sees it.
"""

from __future__ import annotations

import math

import numpy as np

from reasonnav.sim.floorplan import Door, Elevator, FloorPlan, Rect, Room

_EPS = 0.02


def door_gap(rect: Rect, door: Door, wall_thickness: float) -> Rect:
    """The rectangle cut through the wall for a doorway.

    It spans the door's width along the wall and reaches ``wall_thickness`` (plus a little)
    outward from the room's edge, so it joins the room to the corridor beyond the wall.

    Args:
        rect: the room (or elevator car) footprint.
        door: its door.
        wall_thickness: metres.

    Returns:
        [x_min, y_min, x_max, y_max] of the gap, metres.
    """
    x0, y0, x1, y1 = rect
    h = door.width / 2.0
    t = wall_thickness + _EPS
    if door.wall in ("north", "south"):
        cx = x0 + door.offset
        if door.wall == "north":
            return (cx - h, y1 - _EPS, cx + h, y1 + t)
        return (cx - h, y0 - t, cx + h, y0 + _EPS)
    cy = y0 + door.offset
    if door.wall == "east":
        return (x1 - _EPS, cy - h, x1 + t, cy + h)
    return (x0 - t, cy - h, x0 + _EPS, cy + h)


def door_outside(rect: Rect, door: Door, wall_thickness: float) -> tuple[float, float, float]:
    """The doorway's centre on the corridor side of the wall and the outward normal.

    Returns:
        (x, y, yaw): the point where the doorway meets the corridor, and the map-frame yaw
        (radians) pointing from the room out into the corridor.
    """
    x0, y0, x1, y1 = rect
    t = wall_thickness
    if door.wall == "north":
        return (x0 + door.offset, y1 + t, math.pi / 2)
    if door.wall == "south":
        return (x0 + door.offset, y0 - t, -math.pi / 2)
    if door.wall == "east":
        return (x1 + t, y0 + door.offset, 0.0)
    return (x0 - t, y0 + door.offset, math.pi)


def room_door_outside(room: Room, wall_thickness: float) -> tuple[float, float, float]:
    """:func:`door_outside` for a room."""
    return door_outside(room.rect, room.door, wall_thickness)


def elevator_door_outside(elevator: Elevator, wall_thickness: float) -> tuple[float, float, float]:
    """:func:`door_outside` for an elevator car."""
    return door_outside(elevator.rect, elevator.door, wall_thickness)


def plan_bounds(plan: FloorPlan, margin: float = 1.0) -> Rect:
    """Bounding box of every space on every floor, grown by ``margin`` metres."""
    xs0, ys0, xs1, ys1 = [], [], [], []
    for f in plan.floors:
        for r in [c.rect for c in f.corridors] + [r.rect for r in f.rooms]:
            xs0.append(r[0])
            ys0.append(r[1])
            xs1.append(r[2])
            ys1.append(r[3])
    for e in plan.elevators:
        xs0.append(e.rect[0])
        ys0.append(e.rect[1])
        xs1.append(e.rect[2])
        ys1.append(e.rect[3])
    return (min(xs0) - margin, min(ys0) - margin, max(xs1) + margin, max(ys1) + margin)


def _fill(mask: np.ndarray, rect: Rect, origin: tuple[float, float], res: float, value: bool = True) -> None:
    x0, y0, x1, y1 = rect
    c0 = int(math.floor((x0 - origin[0]) / res + 1e-6))
    c1 = int(math.ceil((x1 - origin[0]) / res - 1e-6))
    r0 = int(math.floor((y0 - origin[1]) / res + 1e-6))
    r1 = int(math.ceil((y1 - origin[1]) / res - 1e-6))
    c0, r0 = max(c0, 0), max(r0, 0)
    c1, r1 = min(c1, mask.shape[1]), min(r1, mask.shape[0])
    if c1 > c0 and r1 > r0:
        mask[r0:r1, c0:c1] = value


def free_space(
    plan: FloorPlan,
    level: int,
    resolution: float = 0.05,
    doors: bool = True,
    elevators: bool = True,
    bounds: Rect | None = None,
) -> tuple[np.ndarray, tuple[float, float]]:
    """Rasterise the true free space of one floor.

    Row 0 is the southern edge (the same convention as :class:`reasonnav.types.OccupancyGrid`).

    Args:
        plan: the floor plan.
        level: which floor.
        resolution: metres per cell.
        doors: include doorway gaps (as if every door were open).
        elevators: include elevator cars and their doorways.
        bounds: raster extent; :func:`plan_bounds` when omitted.

    Returns:
        (mask, origin): HxW bool array (True = free) and the map-frame (x, y) of cell (0, 0)'s
        lower-left corner.
    """
    bx0, by0, bx1, by1 = bounds or plan_bounds(plan)
    origin = (bx0, by0)
    h = int(math.ceil((by1 - by0) / resolution))
    w = int(math.ceil((bx1 - bx0) / resolution))
    mask = np.zeros((h, w), dtype=bool)
    floor = plan.floor(level)
    for c in floor.corridors:
        _fill(mask, c.rect, origin, resolution)
    for r in floor.rooms:
        _fill(mask, r.rect, origin, resolution)
        if doors:
            _fill(mask, door_gap(r.rect, r.door, plan.wall_thickness), origin, resolution)
    if elevators:
        for e in plan.elevators:
            if level in e.floors:
                _fill(mask, e.rect, origin, resolution)
                if doors:
                    _fill(mask, door_gap(e.rect, e.door, plan.wall_thickness), origin, resolution)
    return mask, origin
