"""Elevator cars: travel, doors, holding, scheduling, panel placement and errors."""

from __future__ import annotations

import math

import pytest

from reasonnav.sim.elevator import (
    DWELL_TIME,
    PANEL_HEIGHT,
    PANEL_OFFSET,
    DoorsState,
    ElevatorBank,
    FloorNotServedError,
    UnknownElevatorError,
)
from reasonnav.sim.floorplan import Corridor, Door, Elevator, Floor, FloorPlan, Start
from reasonnav.sim.layout import elevator_door_outside


def _plan(floors: tuple[int, ...] = (1, 2, 3), travel_time: float = 4.0) -> FloorPlan:
    """A corridor y 0..2.4 on each floor; car E1 north of it (x 4..6, y 2.6..4.6), door on its south wall."""
    return FloorPlan(
        name="lift_test",
        floors=[Floor(level=lv, corridors=[Corridor(id=f"C{lv}", rect=(0.0, 0.0, 12.0, 2.4))]) for lv in floors],
        elevators=[
            Elevator(
                id="E1",
                rect=(4.0, 2.6, 6.0, 4.6),
                door=Door(wall="south", offset=1.0, width=1.2),
                floors=list(floors),
                travel_time=travel_time,
            ),
            Elevator(
                id="E2",
                rect=(8.0, 2.6, 10.0, 4.6),
                door=Door(wall="south", offset=1.0, width=1.2),
                floors=[floors[0], floors[-1]],
                travel_time=travel_time,
            ),
        ],
        start=Start(floor=floors[0], x=1.0, y=1.2),
    )


def test_call_on_own_floor_opens_dwells_and_closes():
    bank = ElevatorBank(_plan())
    bank.update(0.0)
    car = bank.car("E1")
    assert car.floor == 1 and car.doors_state is DoorsState.CLOSED and car.door_open_fraction == 0.0
    bank.call("E1", 1, now=0.0)
    bank.update(1.0)
    car = bank.car("E1")
    assert car.doors_state is DoorsState.OPENING
    assert car.door_open_fraction == pytest.approx(0.5)
    bank.update(2.0)
    assert bank.car("E1").doors_open and bank.car("E1").door_open_fraction == pytest.approx(1.0)
    bank.update(2.0 + DWELL_TIME - 0.1)
    assert bank.car("E1").doors_open
    bank.update(2.0 + DWELL_TIME + 1.0)
    car = bank.car("E1")
    assert car.doors_state is DoorsState.CLOSING and car.door_open_fraction == pytest.approx(0.5)
    bank.update(2.0 + DWELL_TIME + 2.5)
    assert bank.car("E1").doors_state is DoorsState.CLOSED and bank.car("E1").door_open_fraction == 0.0
    kinds = [e["event"] for e in bank.events if e["elevator"] == "E1"]
    assert kinds == ["call", "doors_opening", "doors_open", "doors_closing", "doors_closed"]


def test_car_travels_travel_time_per_floor_then_opens():
    bank = ElevatorBank(_plan(travel_time=4.0))
    bank.update(0.0)
    bank.call("E1", 3, now=0.0)
    car = bank.car("E1")
    assert car.moving and car.target == 3
    bank.update(4.0)
    car = bank.car("E1")
    assert car.position == pytest.approx(2.0) and car.floor == 2 and car.moving
    assert car.door_open_fraction == 0.0
    bank.update(7.9)
    assert bank.car("E1").moving
    bank.update(8.0)
    car = bank.car("E1")
    assert not car.moving and car.floor == 3 and car.target is None
    bank.update(10.0)
    assert bank.car("E1").doors_open
    arrive = [e for e in bank.events if e["event"] == "arrive"]
    assert arrive == [{"t": 8.0, "elevator": "E1", "event": "arrive", "level": 3}]
    # The other car did not move.
    assert bank.car("E2").floor == 1 and not bank.car("E2").moving


def test_stops_on_the_way_and_serves_calls_in_travel_order():
    bank = ElevatorBank(_plan(floors=(1, 2, 3, 4), travel_time=2.0))
    bank.update(0.0)
    bank.request("E1", 4, now=0.0)
    bank.call("E1", 2, now=1.0)  # the car is at 1.5, going up: stop at 2 first
    assert bank.call_lit("E1", 2) and bank.call_lit("E1", 4)
    bank.update(2.0)
    car = bank.car("E1")
    assert car.floor == 2 and not car.moving and car.doors_state is DoorsState.OPENING
    assert not bank.call_lit("E1", 2)
    bank.request("E1", 1, now=3.0)  # below: served after 4 (keeps going up)
    bank.update(60.0)
    arrivals = [e["level"] for e in bank.events if e["event"] == "arrive"]
    assert arrivals == [2, 4, 1]
    assert bank.car("E1").stops == ()


def test_hold_keeps_doors_open_and_reopens_closing_doors():
    bank = ElevatorBank(_plan())
    bank.update(0.0)
    bank.call("E1", 1, now=0.0)
    bank.update(2.0)
    bank.hold("E1", True)
    for t in range(3, 40):
        bank.update(float(t))
        assert bank.car("E1").doors_open
    bank.hold("E1", False)
    bank.update(40.5)  # grace after the doorway clears (last held update was t=39)
    assert bank.car("E1").doors_open
    bank.update(42.5)
    assert bank.car("E1").doors_state is DoorsState.CLOSING
    bank.hold("E1", True)  # something steps into the closing doors
    bank.update(42.6)
    assert bank.car("E1").doors_state is DoorsState.OPENING
    bank.hold("E1", False)
    bank.update(43.0)
    car = bank.car("E1")
    assert car.doors_state is DoorsState.OPENING and 0.25 < car.door_open_fraction < 1.0
    bank.update(44.5)  # re-opening from where the doors were takes the rest of the 2 s
    assert bank.car("E1").doors_open
    assert any(e["event"] == "doors_reopening" for e in bank.events)


def test_call_while_closing_reopens_and_call_while_open_extends():
    bank = ElevatorBank(_plan())
    bank.update(0.0)
    bank.call("E1", 1, now=0.0)
    bank.update(2.0 + DWELL_TIME - 1.0)
    bank.call("E1", 1, now=2.0 + DWELL_TIME - 1.0)  # extends the dwell
    bank.update(2.0 + DWELL_TIME + 1.0)
    assert bank.car("E1").doors_open
    t_close = 2.0 + 2 * DWELL_TIME - 1.0
    bank.update(t_close + 1.0)
    assert bank.car("E1").doors_state is DoorsState.CLOSING
    bank.call("E1", 1, now=t_close + 1.0)
    bank.update(t_close + 1.5)
    assert bank.car("E1").doors_state is DoorsState.OPENING


def test_car_at_and_doorway_geometry():
    bank = ElevatorBank(_plan())
    assert bank.car_at(1, 5.0, 3.5) == "E1"
    assert bank.car_at(2, 9.0, 3.5) is None  # E2 does not serve level 2
    assert bank.car_at(3, 9.0, 3.5) == "E2"
    assert bank.car_at(1, 5.0, 1.0) is None  # corridor
    assert bank.in_doorway("E1", 5.0, 2.5)
    assert not bank.in_doorway("E1", 5.0, 1.0)


def test_panel_is_right_of_the_door_seen_from_the_corridor():
    plan = _plan()
    bank = ElevatorBank(plan)
    x, y, out = elevator_door_outside(plan.elevators[0], plan.wall_thickness)
    assert out == pytest.approx(-math.pi / 2)  # door faces south into the corridor
    pose = bank.panel_pose("E1", 2)
    # Facing the door from the corridor means facing north, so "right" is east (+x).
    assert pose.x == pytest.approx(x + PANEL_OFFSET)
    assert pose.y == pytest.approx(y)
    assert pose.z == pytest.approx(PANEL_HEIGHT)
    assert pose.yaw == pytest.approx(out)
    # Beside the doorway, not in it.
    assert not bank.in_doorway("E1", pose.x, pose.y - 0.05)


def test_errors_name_what_is_wrong():
    bank = ElevatorBank(_plan())
    with pytest.raises(UnknownElevatorError, match="E9.*E1"):
        bank.car("E9")
    with pytest.raises(KeyError):
        bank.call("E9", 1, now=0.0)
    with pytest.raises(FloorNotServedError, match="does not serve level 2"):
        bank.call("E2", 2, now=0.0)
    with pytest.raises(FloorNotServedError):
        bank.panel_pose("E1", 7)
    with pytest.raises(ValueError, match="serve level 5"):
        bank.request("E1", 5, now=0.0)
    bank.update(10.0)
    with pytest.raises(ValueError, match="backwards"):
        bank.update(5.0)
    with pytest.raises(FloorNotServedError):
        ElevatorBank(_plan(), start_floors={"E2": 2})
    with pytest.raises(UnknownElevatorError):
        ElevatorBank(_plan(), start_floors={"X": 1})


def test_start_floor_defaults_to_plan_start_and_large_steps_match_small_steps():
    plan = _plan(floors=(1, 2, 3))
    fine = ElevatorBank(plan, start_floors={"E1": 3})
    coarse = ElevatorBank(plan, start_floors={"E1": 3})
    assert ElevatorBank(plan).car("E1").floor == 1
    for bank in (fine, coarse):
        bank.update(0.0)
        bank.call("E1", 1, now=0.0)
        bank.request("E1", 2, now=0.5)
    for i in range(6, 401):
        fine.update(i * 0.1)
    coarse.update(40.0)
    a, b = fine.car("E1"), coarse.car("E1")
    assert (a.floor, a.doors_state, a.moving) == (b.floor, b.doors_state, b.moving)
    ev = lambda bank: [(e["event"], e["level"], e["t"]) for e in bank.events]  # noqa: E731
    assert ev(fine) == ev(coarse)
