"""Is a delivery goal possible in this building? Checked before the episode clock starts.

This is the simulator refusing an impossible task, not a hint to the agent: the agent is never told
where the room is. A goal is impossible when the room number is not in the plan, when a staff name
is in neither the directory nor a room's ``occupant``, or when the goal room's floor cannot be
reached from the start floor by the plan's elevators (each elevator joins the floors it serves).

``reasonnav run`` and ``reasonnav world validate --goal`` call :func:`check_goal`; so can any other
runner (the benchmark, the ROS agent with ``--world``). :func:`check_start` does the same for a
start pose given on the command line or in a suite: a finite point in free space on an existing floor.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from reasonnav.errors import StartPoseError, UnreachableGoalError, shorten
from reasonnav.sim.directory import StaffDirectory
from reasonnav.sim.floorplan import START_CLEARANCE, FloorPlan, floor_free_rects, in_free_space


@dataclass(frozen=True)
class GoalCheck:
    """A possible goal.

    Attributes:
        room: the goal room's number.
        floor: the goal room's floor level.
        via_directory: the goal was a staff name looked up in the directory.
        floors_path: floor levels from the start floor to the goal floor (one entry when the same).
    """

    room: str
    floor: int
    via_directory: bool
    floors_path: tuple[int, ...]


def reachable_floors(plan: FloorPlan, start_floor: int) -> dict[int, int | None]:
    """Floors reachable from ``start_floor`` by elevator rides, each mapped to the floor it is reached from."""
    prev: dict[int, int | None] = {start_floor: None}
    queue = deque([start_floor])
    while queue:
        level = queue.popleft()
        for e in plan.elevators:
            if level in e.floors:
                for other in e.floors:
                    if other not in prev:
                        prev[other] = level
                        queue.append(other)
    return prev


def check_goal(plan: FloorPlan, goal: str | None, start_floor: int | None = None) -> GoalCheck | None:
    """Check that ``goal`` can be reached in ``plan`` from ``start_floor`` (default: the plan's start).

    Args:
        plan: the building.
        goal: a room number (``"3027"``, ``"Room 3027"``), a staff name, or None (the task is asked
            from a person: nothing to check).
        start_floor: the floor the robot starts on.

    Returns:
        Where the goal is, or None for a None goal.

    Raises:
        GoalError: a malformed goal string (:func:`reasonnav.episode.parse_goal`).
        UnreachableGoalError: the room is absent, the name is not in the directory, or no chain of
            elevators joins the start floor to the goal floor (one line naming which).
    """
    if goal is None:
        return None
    start_floor = plan.start.floor if start_floor is None else int(start_floor)
    from reasonnav.episode import parse_goal  # the episode's own reading of a goal string

    text = str(goal).strip()
    shown = shorten(repr(text), 80)
    _, goal_room = parse_goal(text)
    numbers = {r.number.upper(): (f.level, r.number) for f in plan.floors for r in f.rooms}
    via_directory = False
    if goal_room is not None:
        hit = numbers.get(goal_room.upper()) or numbers.get(text.upper())
        if hit is None:  # the same room printed another way ("a105" for plate "A-105"): reasonnav.labels
            from reasonnav.labels import label_key

            by_key = {label_key(r.number): (f.level, r.number) for f in plan.floors for r in f.rooms}
            hit = by_key.get(label_key(goal_room))
        if hit is None:
            raise UnreachableGoalError(
                f"goal room {shown} is not in floor plan {plan.name!r} ({len(numbers)} rooms): the task is impossible"
            )
    else:
        number = StaffDirectory(plan).lookup(text)
        if number is None or number.upper() not in numbers:
            raise UnreachableGoalError(
                f"goal {shown} is not a name in the staff directory of {plan.name!r}: the task is impossible"
            )
        hit = numbers[number.upper()]
        via_directory = True
    level, room = hit
    prev = reachable_floors(plan, start_floor)
    if level not in prev:
        raise UnreachableGoalError(
            f"goal room {room} is on floor {level}, which no elevator connects to the start floor {start_floor} "
            f"in {plan.name!r}: the task is impossible"
        )
    path = [level]
    while (p := prev[path[-1]]) is not None:
        path.append(p)
    return GoalCheck(room=room, floor=level, via_directory=via_directory, floors_path=tuple(reversed(path)))


def check_start(plan: FloorPlan, x: float, y: float, floor: int | None = None, yaw: float = 0.0) -> int:
    """Check a start pose: finite numbers, an existing floor, free space with the robot's clearance.

    Args:
        plan: the building.
        x: metres, map frame.
        y: metres, map frame.
        floor: floor level (default: the plan's start floor).
        yaw: degrees.

    Returns:
        The floor level.

    Raises:
        StartPoseError: NaN or infinite values, an unknown floor, a point outside the building or
            inside (or closer than :data:`~reasonnav.sim.floorplan.START_CLEARANCE` to) a wall.
    """
    level = plan.start.floor if floor is None else floor
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        raise StartPoseError(f"start ({x}, {y}, yaw {yaw}) must be finite numbers")
    levels = [f.level for f in plan.floors]
    if level not in levels:
        raise StartPoseError(f"start floor {level} does not exist in {plan.name!r} (floors: {levels})")
    rects = floor_free_rects(plan, plan.floor(level))
    if not in_free_space(rects, x, y):
        xs = [v for r in rects for v in (r[0], r[2])]
        ys = [v for r in rects for v in (r[1], r[3])]
        where = ("outside the building" if not (min(xs) <= x <= max(xs) and min(ys) <= y <= max(ys))
                 else "inside a wall")
        raise StartPoseError(f"start ({x}, {y}) on floor {level} is {where}: not in a corridor or room of "
                             f"{plan.name!r}")
    if not in_free_space(rects, x, y, START_CLEARANCE):
        raise StartPoseError(f"start ({x}, {y}) on floor {level} is closer than {START_CLEARANCE} m to a wall")
    return level
