"""SPL's shortest path for a goal on another floor: walk to an elevator, ride, walk to the door."""

from __future__ import annotations

import math

from reasonnav.evaluation import Task, shortest_path_length
from reasonnav.sim.floorplan import load_floorplan
from reasonnav.sim.layout import door_outside, room_door_outside


def test_goal_on_another_floor_has_a_shortest_path_through_the_elevator():
    plan = load_floorplan("two_floor")
    floor, room = next((f, r) for f in plan.floors if f.level != plan.start.floor for r in f.rooms)
    task = Task(id="t", world="two_floor", goal=room.number)
    length = shortest_path_length("two_floor", task)
    assert length is not None
    # At least the straight lines start -> elevator door -> goal door, for the best elevator.
    gx, gy, _ = room_door_outside(room, plan.wall_thickness)
    lower = min(
        math.dist((plan.start.x, plan.start.y), door_outside(e.rect, e.door, plan.wall_thickness)[:2])
        + math.dist(door_outside(e.rect, e.door, plan.wall_thickness)[:2], (gx, gy))
        for e in plan.elevators
        if floor.level in e.floors
    )
    assert lower - 0.3 <= length <= 2.5 * lower
