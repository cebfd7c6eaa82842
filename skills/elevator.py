"""Elevator skill (paper appendix, multi-floor extension).

Press the call button (out of reach from the stand-off pose: step up to the door, press again),
wait until the door opens (centre depth of the camera over a threshold), enter, turn to face the
door, ask the person inside for the floor ("Could you press floor N, please?"), wait for the door
to close and open again, exit, reset the map and landmarks and record the new floor.

A ride that fails half-way (no door, nobody pressing the floor, a car that never arrives) must
leave the robot where the tree can go on: if it went into the car, the doors are opened again
(the current floor's button) and it drives out; the maps are reset if the floor changed; the ride
is logged ``elevator_ride_failed`` with the failed step's reason and the skill fails with it.
"""

from __future__ import annotations

import math

import py_trees

from reasonnav.behaviors import keys
from reasonnav.behaviors.approach_closer import ApproachCloser
from reasonnav.behaviors.elevator_moves import (
    EnterElevator,
    ExitElevator,
    FloorChanged,
    InCar,
    MarkInCar,
    NeedsRide,
    NoteRideFailure,
    OnFloor,
    OpenCarDoors,
    RideFailed,
)
from reasonnav.behaviors.pan_tilt import PointHeadAt
from reasonnav.behaviors.press_button import PressButton
from reasonnav.behaviors.recovery import create_recovery, spin_recovery
from reasonnav.behaviors.reset_maps import ResetMaps
from reasonnav.behaviors.rotate import Rotate
from reasonnav.behaviors.speak import Speak
from reasonnav.behaviors.wait_door_open import WaitDoorOpen
from reasonnav.behaviors.wait_for import ClockTimeout, WaitFor
from reasonnav.skills.common import approach_with_recovery, head_home

FLOOR_REQUEST = "Could you press floor {floor}, please?"
INSIDE_OPEN_DEPTH = 1.3
"""Metres of centre depth above which the door is open, seen from inside the car."""
CALL_PANEL_DISTANCE = 0.6
"""Metres in front of the elevator door to stand when the call button was out of reach."""


def create_elevator_subtree(config: object) -> py_trees.behaviour.Behaviour:
    """The elevator ride, and the clean-up when it fails half-way.

    ``Selector(ride, Sequence(note why, leave the car (best effort), reset maps if the floor changed
    (best effort), RideFailed))``: the ride is one Sequence (memory), each wait bounded on the robot clock.

    Args:
        config: a TreeConfig (elevator_standoff, door_open_depth, door_wait_timeout).
    """
    ride = _ride(config)
    leave = py_trees.composites.Sequence(
        name="Leave the car",
        memory=True,
        children=[
            InCar(),
            py_trees.decorators.FailureIsSuccess(name="Open the doors (best effort)", child=OpenCarDoors()),
            WaitFor(name="Doors opening", duration=3.0),
            create_recovery(ExitElevator(name="Exit after a failed ride"), spin_recovery(angle=0.3, wait=2.0),
                            retries=3),
            MarkInCar(name="Out of the car", inside=False),
        ],
    )
    reset = py_trees.composites.Sequence(name="New floor: reset maps", memory=True,
                                         children=[FloorChanged(), ResetMaps(name="Reset maps after a failed ride")])
    note = NoteRideFailure(ride)
    after = py_trees.composites.Sequence(
        name="After a failed ride",
        memory=True,
        children=[
            note,
            py_trees.decorators.FailureIsSuccess(name="Leave the car (if inside)", child=leave),
            py_trees.decorators.FailureIsSuccess(name="Reset maps (if the floor changed)", child=reset),
            RideFailed(note),
        ],
    )
    return py_trees.composites.Selector(name="Elevator skill", memory=True, children=[ride, after])


def _ride(config: object) -> py_trees.behaviour.Behaviour:
    """The ride itself: approach, call, enter, ask for the floor, wait, exit, reset the maps."""
    wait = float(config.door_wait_timeout)  # type: ignore[attr-defined]
    return py_trees.composites.Sequence(
        name="Elevator ride",
        memory=True,
        children=[
            NeedsRide(),
            approach_with_recovery(config, standoff=config.elevator_standoff, name="Approach elevator"),  # type: ignore[attr-defined]
            head_home(),
            # The panel sits beside the door: from the stand-off pose it can be just out of reach
            # (an approach that stopped within tolerance, short of it); step up to the door and press again.
            create_recovery(
                PressButton(name="Press call", target="call"),
                ApproachCloser(name="Step up to the call panel", landmark_key=keys.LANDMARK, fallback_key=None,
                               distance=CALL_PANEL_DISTANCE),
                retries=1,
            ),
            # Paper: "the robot moves to face the door" - here the head turns to the door's centre.
            py_trees.decorators.FailureIsSuccess(name="Look at door (best effort)",
                                                 child=PointHeadAt(name="Look at door")),
            ClockTimeout("Door open? (bounded)", WaitDoorOpen(name="Wait door open"), wait),
            MarkInCar(name="Going in", inside=True),  # from here on a failure means: get out first
            create_recovery(EnterElevator(), spin_recovery(angle=0.3, wait=2.0), retries=3),
            Rotate(name="Face the door", angle=math.pi),
            head_home(),
            Speak(name="Ask for floor", text=FLOOR_REQUEST, text_key=None),
            # Inside, the door is ~1 m away (closed: ~0.6 m of depth); the corridor beyond is >= 1.2 m.
            ClockTimeout("Door closed? (bounded)", WaitDoorOpen(name="Wait door closed", open=False,
                                                                threshold=INSIDE_OPEN_DEPTH), wait),
            ClockTimeout("Door open again? (bounded)", WaitDoorOpen(name="Wait door open on arrival",
                                                                    threshold=INSIDE_OPEN_DEPTH), wait),
            OnFloor(),
            create_recovery(ExitElevator(), spin_recovery(angle=0.3, wait=2.0), retries=3),
            MarkInCar(name="Out", inside=False),
            ResetMaps(),
        ],
    )
