"""Door skill (room-label reading, paper Sec. 3.2).

Approach the door, pan the camera while the detector looks for a ``room label``, move closer
to it, read it (backend prompt 2), attach the text to the door; the episode guard ends the
episode when it is the goal.
"""

from __future__ import annotations

import py_trees

from reasonnav.behaviors.approach_closer import ApproachCloser
from reasonnav.behaviors.confirm_sighting import ConfirmSighting
from reasonnav.behaviors.pan_tilt import PanTiltSearch
from reasonnav.behaviors.read_label import ReadLabel
from reasonnav.behaviors.recovery import create_recovery, spin_recovery
from reasonnav.skills.common import approach_with_recovery, head_home, head_home_on_failure


def create_door_subtree(config: object) -> py_trees.behaviour.Behaviour:
    """Sequence: Approach, ConfirmSighting, PanTiltSearch(room label), ApproachCloser, ReadLabel, head home.

    ConfirmSighting stops at a "door" the detector no longer reports from the approach pose (a
    wall panel taken for a door) before the label search's seven head poses.

    A failure half-way (no label, unreadable plate, blocked reading pose) brings the head home
    first and fails with the failed step's reason (:func:`head_home_on_failure`).

    Args:
        config: a TreeConfig.
    """
    steps = py_trees.composites.Sequence(
        name="Door skill steps",
        memory=True,
        children=[
            approach_with_recovery(config, standoff=config.door_standoff, name="Approach door"),  # type: ignore[attr-defined]
            ConfirmSighting(name="Door still seen"),
            PanTiltSearch(name="Search room label"),
            create_recovery(ApproachCloser(name="Move closer to label"), spin_recovery(), retries=3),
            ReadLabel(),
            head_home(),
        ],
    )
    return head_home_on_failure(steps, name="Door skill")
