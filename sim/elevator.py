"""Elevator logic for the simulator: cars, calls from corridors, requests from inside, doors.

Each elevator of a floor plan is one car in its own shaft. A car moves at ``Elevator.travel_time``
seconds per storey (level difference), stops at requested levels in the direction it is going
(a collective, SCAN-style controller), opens its doors over ``door_time`` seconds, keeps them open
for ``dwell_time`` seconds (longer while :meth:`ElevatorBank.hold` says something is in the
doorway), and closes them over ``door_time`` seconds. The world builder draws the doors and the
call panel from :meth:`ElevatorBank.car` and :meth:`ElevatorBank.panel_pose`; the simulated robot
presses buttons through :meth:`ElevatorBank.call` (corridor panel) and :meth:`ElevatorBank.request`
(the car's panel, pressed by a helpful person in the paper's demo).

Time is the simulator's clock in seconds; every public method that takes ``now`` first advances
the state machine to ``now``. Time must not go backwards.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

from reasonnav.sim.floorplan import Elevator, FloorPlan
from reasonnav.sim.layout import door_gap, elevator_door_outside

DOOR_TIME = 2.0
"""Seconds for the doors to open fully (and to close fully)."""
DWELL_TIME = 8.0
"""Seconds the doors stay fully open before closing."""
HOLD_GRACE = 2.0
"""Seconds the doors stay open after the doorway is cleared."""
PANEL_OFFSET = 0.8
"""Metres from the door centre to the call panel, to the right as seen from the corridor."""
PANEL_HEIGHT = 1.1
"""Height of the call panel's centre above the floor, metres."""


class ElevatorError(Exception):
    """Base class for elevator errors."""


class UnknownElevatorError(ElevatorError, KeyError):
    """An elevator id that the floor plan does not have."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else "unknown elevator"


class FloorNotServedError(ElevatorError, ValueError):
    """A level that an elevator does not stop at."""


class DoorsState(enum.Enum):
    """Where a car's doors are in their cycle."""

    CLOSED = "closed"
    OPENING = "opening"
    OPEN = "open"
    CLOSING = "closing"


@dataclass
class CarState:
    """The observable state of one elevator car.

    Attributes:
        id: elevator id.
        floor: the level the car is at, or (while moving) the served level nearest to it.
        target: the level the car is travelling to; None when it is not moving.
        door_open_fraction: 0 (closed) ... 1 (fully open).
        moving: whether the car is between floors.
        doors_state: the doors' phase.
        position: the car's continuous level (e.g. 3.5 is half way between 3 and 4).
        stops: levels with a pending call or request, sorted.
        held: whether something is reported in the doorway (see :meth:`ElevatorBank.hold`).
    """

    id: str
    floor: int
    target: int | None
    door_open_fraction: float
    moving: bool
    doors_state: DoorsState
    position: float = 0.0
    stops: tuple[int, ...] = ()
    held: bool = False

    @property
    def doors_open(self) -> bool:
        """True while the doors are fully open."""
        return self.doors_state is DoorsState.OPEN


@dataclass(frozen=True)
class PanelPose:
    """Where a call panel hangs.

    Attributes:
        x: metres East (on the wall's corridor face).
        y: metres North.
        z: height of the panel centre above the floor, metres.
        yaw: direction the panel's face points (into the corridor), radians CCW from East.
    """

    x: float
    y: float
    z: float
    yaw: float


@dataclass
class _Car:
    spec: Elevator
    position: float
    direction: int = 0  # +1 up, -1 down, 0 idle
    target: int | None = None
    doors: DoorsState = DoorsState.CLOSED
    fraction: float = 0.0
    open_until: float = 0.0
    stops: set[int] = field(default_factory=set)
    held: bool = False

    @property
    def floor(self) -> int:
        return min(self.spec.floors, key=lambda lv: (abs(lv - self.position), lv))

    @property
    def moving(self) -> bool:
        return self.target is not None


class ElevatorBank:
    """All elevators of a floor plan, advanced by the simulator clock.

    Args:
        plan: the floor plan.
        door_time: seconds to open (and to close) the doors.
        dwell_time: seconds the doors stay fully open.
        start_floors: initial level per elevator id; default the plan's start floor when the
            elevator serves it, else its lowest level.

    Attributes:
        events: every call, request, departure, arrival and door phase change, as dicts with
            keys ``t`` (s), ``elevator``, ``event`` and ``level``.
    """

    def __init__(
        self,
        plan: FloorPlan,
        door_time: float = DOOR_TIME,
        dwell_time: float = DWELL_TIME,
        start_floors: dict[str, int] | None = None,
    ) -> None:
        if door_time <= 0 or dwell_time < 0:
            raise ValueError(f"door_time must be > 0 and dwell_time >= 0, got {door_time}, {dwell_time}")
        self.plan = plan
        self.door_time = float(door_time)
        self.dwell_time = float(dwell_time)
        self.events: list[dict] = []
        self._now: float | None = None
        self._cars: dict[str, _Car] = {}
        start_floors = start_floors or {}
        for e in plan.elevators:
            if e.id in self._cars:
                raise ValueError(f"duplicate elevator id {e.id!r} in floor plan {plan.name!r}")
            if e.travel_time <= 0:
                raise ValueError(f"elevator {e.id!r}: travel_time must be > 0, got {e.travel_time}")
            level = start_floors.get(e.id, plan.start.floor if plan.start.floor in e.floors else min(e.floors))
            if level not in e.floors:
                raise FloorNotServedError(f"elevator {e.id!r} does not serve start level {level}; serves {e.floors}")
            self._cars[e.id] = _Car(spec=e, position=float(level))
        unknown = set(start_floors) - set(self._cars)
        if unknown:
            raise UnknownElevatorError(f"start_floors names unknown elevators {sorted(unknown)}")

    # ------------------------------------------------------------------ queries

    @property
    def ids(self) -> list[str]:
        """Elevator ids in floor-plan order."""
        return list(self._cars)

    def spec(self, eid: str) -> Elevator:
        """The floor-plan entry of an elevator."""
        return self._get(eid).spec

    def car(self, eid: str) -> CarState:
        """A snapshot of one car (as of the last update)."""
        c = self._get(eid)
        return CarState(
            id=eid,
            floor=c.floor,
            target=c.target,
            door_open_fraction=c.fraction,
            moving=c.moving,
            doors_state=c.doors,
            position=c.position,
            stops=tuple(sorted(c.stops)),
            held=c.held,
        )

    def car_at(self, level: int, x: float, y: float) -> str | None:
        """Which elevator's car footprint contains (x, y) on a level.

        This is geometry only: the footprint of a shaft on a level it serves, whether or not the car
        is there (the car can only be entered through open doors, which only open where it is).

        Args:
            level: floor level.
            x: metres East.
            y: metres North.

        Returns:
            The elevator id, or None.
        """
        for eid, c in self._cars.items():
            x0, y0, x1, y1 = c.spec.rect
            if level in c.spec.floors and x0 <= x <= x1 and y0 <= y <= y1:
                return eid
        return None

    def in_doorway(self, eid: str, x: float, y: float) -> bool:
        """Whether (x, y) is inside the elevator's door gap (the cut through the shaft wall)."""
        c = self._get(eid)
        x0, y0, x1, y1 = door_gap(c.spec.rect, c.spec.door, self.plan.wall_thickness)
        return x0 <= x <= x1 and y0 <= y <= y1

    def panel_pose(self, eid: str, level: int) -> PanelPose:
        """The call panel beside the elevator door on a level.

        The panel sits on the wall's corridor face, :data:`PANEL_OFFSET` m to the right of the door
        centre as seen by someone in the corridor facing the door, :data:`PANEL_HEIGHT` m up, its face
        pointing into the corridor.

        Raises:
            UnknownElevatorError: no such elevator.
            FloorNotServedError: the elevator does not serve ``level``.
        """
        c = self._get(eid)
        self._check_level(c, level)
        x, y, out = elevator_door_outside(c.spec, self.plan.wall_thickness)
        # Facing the door means facing out + pi; the viewer's right is that minus pi/2 = out + pi/2.
        right = out + math.pi / 2.0
        return PanelPose(
            x=x + PANEL_OFFSET * math.cos(right),
            y=y + PANEL_OFFSET * math.sin(right),
            z=PANEL_HEIGHT,
            yaw=out,
        )

    def call_lit(self, eid: str, level: int) -> bool:
        """Whether a call or request for ``level`` is pending (the button is lit)."""
        c = self._get(eid)
        self._check_level(c, level)
        return level in c.stops

    # ------------------------------------------------------------------ commands

    def call(self, eid: str, level: int, now: float) -> None:
        """Press the call button on a corridor panel.

        Args:
            eid: elevator id.
            level: the level of the panel pressed.
            now: simulator time, seconds.
        """
        self._press(eid, level, now, "call")

    def request(self, eid: str, level: int, now: float) -> None:
        """Press a floor button inside the car.

        Args:
            eid: elevator id.
            level: the level wanted.
            now: simulator time, seconds.
        """
        self._press(eid, level, now, "request")

    def hold(self, eid: str, held: bool = True) -> None:
        """Report whether something is in the doorway (the door sensor).

        While held, open doors stay open and closing doors re-open; the doors close
        :data:`HOLD_GRACE` s after the last update at which the doorway was held (but not before the
        normal dwell ends). The simulator calls this every step with whether the robot (or a person)
        stands in :meth:`in_doorway`.
        """
        self._get(eid).held = bool(held)

    def update(self, now: float) -> None:
        """Advance every car to time ``now`` (seconds)."""
        if not math.isfinite(now):
            raise ValueError(f"time must be finite, got {now}")
        if self._now is None:
            self._now = float(now)
            return
        if now < self._now - 1e-9:
            raise ValueError(f"elevator time went backwards: {now} < {self._now}")
        t0 = self._now
        for eid, c in self._cars.items():
            self._advance(eid, c, t0, float(now))
        self._now = max(self._now, float(now))

    # ------------------------------------------------------------------ internals

    def _get(self, eid: str) -> _Car:
        try:
            return self._cars[eid]
        except KeyError:
            raise UnknownElevatorError(
                f"no elevator {eid!r} in floor plan {self.plan.name!r}; elevators are {sorted(self._cars)}"
            ) from None

    @staticmethod
    def _check_level(c: _Car, level: int) -> None:
        if level not in c.spec.floors:
            raise FloorNotServedError(f"elevator {c.spec.id!r} does not serve level {level}; serves {c.spec.floors}")

    def _log(self, t: float, eid: str, event: str, level: int | None) -> None:
        self.events.append({"t": round(t, 3), "elevator": eid, "event": event, "level": level})

    def _press(self, eid: str, level: int, now: float, kind: str) -> None:
        c = self._get(eid)
        self._check_level(c, level)
        self.update(now)
        t = self._now if self._now is not None else float(now)
        self._log(t, eid, kind, level)
        if not c.moving and c.floor == level and abs(c.position - level) < 1e-9:
            # Pressed where the car stands: open (or keep open) the doors.
            if c.doors is DoorsState.OPEN:
                c.open_until = max(c.open_until, t + self.dwell_time)
                return
            if c.doors is DoorsState.CLOSING:
                c.doors = DoorsState.OPENING
                self._log(t, eid, "doors_reopening", level)
                return
            if c.doors is DoorsState.OPENING:
                return
        c.stops.add(level)
        # A new press can start an idle car at once.
        self._advance(eid, c, t, t)

    def _next_target(self, c: _Car) -> int | None:
        if not c.stops:
            return None
        pos = c.position
        if c.direction > 0:
            ahead = [s for s in c.stops if s >= pos - 1e-9]
            if ahead:
                return min(ahead)
        elif c.direction < 0:
            ahead = [s for s in c.stops if s <= pos + 1e-9]
            if ahead:
                return max(ahead)
        return min(c.stops, key=lambda s: (abs(s - pos), s))

    def _advance(self, eid: str, c: _Car, t: float, now: float) -> None:
        """Run one car's state machine from ``t`` to ``now``, event by event."""
        for _ in range(10_000):  # each pass handles one phase change; the bound only guards against bugs
            level = c.floor
            if c.target is not None:
                # Re-aim at a nearer stop ahead in the direction of travel (stop on the way).
                better = self._next_target(c)
                if better is not None and (better - c.position) * c.direction > 1e-9:
                    if abs(better - c.position) < abs(c.target - c.position):
                        c.target = better
                speed = 1.0 / c.spec.travel_time
                t_arrive = t + abs(c.target - c.position) / speed
                if t_arrive > now:
                    c.position += c.direction * speed * (now - t)
                    return
                t = t_arrive
                c.position = float(c.target)
                arrived = c.target
                c.target = None
                c.stops.discard(arrived)
                self._log(t, eid, "arrive", arrived)
                c.doors = DoorsState.OPENING
                self._log(t, eid, "doors_opening", arrived)
                continue
            if c.doors is DoorsState.OPENING:
                t_open = t + (1.0 - c.fraction) * self.door_time
                if t_open > now:
                    c.fraction += (now - t) / self.door_time
                    return
                t = t_open
                c.fraction = 1.0
                c.doors = DoorsState.OPEN
                c.open_until = t + self.dwell_time
                self._log(t, eid, "doors_open", level)
                continue
            if c.doors is DoorsState.OPEN:
                c.stops.discard(level)  # a call here is served while the doors are open
                if c.held:
                    c.open_until = max(c.open_until, now + HOLD_GRACE)
                if c.open_until > now:
                    return
                t = max(t, c.open_until)
                c.doors = DoorsState.CLOSING
                self._log(t, eid, "doors_closing", level)
                continue
            if c.doors is DoorsState.CLOSING:
                if c.held or level in c.stops:
                    c.stops.discard(level)
                    c.doors = DoorsState.OPENING
                    self._log(t, eid, "doors_reopening", level)
                    continue
                t_closed = t + c.fraction * self.door_time
                if t_closed > now:
                    c.fraction -= (now - t) / self.door_time
                    return
                t = t_closed
                c.fraction = 0.0
                c.doors = DoorsState.CLOSED
                self._log(t, eid, "doors_closed", level)
                continue
            # Doors closed and not moving: serve the next stop, if any.
            nxt = self._next_target(c)
            if nxt is None:
                c.direction = 0
                return
            if abs(nxt - c.position) < 1e-9:
                c.stops.discard(nxt)
                c.doors = DoorsState.OPENING
                self._log(t, eid, "doors_opening", nxt)
                continue
            c.direction = 1 if nxt > c.position else -1
            c.target = nxt
            self._log(t, eid, "depart", level)
        raise RuntimeError(f"elevator {eid!r} state machine did not settle")  # pragma: no cover
