"""Sign skill (sign reading, paper Sec. 3.2): approach, read, bin arrows into global cardinals, attach."""

from __future__ import annotations

import py_trees

from reasonnav.behaviors import keys
from reasonnav.behaviors.approach_closer import ApproachCloser
from reasonnav.behaviors.read_sign import ReadSign
from reasonnav.behaviors.recovery import create_recovery, spin_recovery
from reasonnav.skills.common import approach_with_recovery, head_home, head_home_on_failure


def create_sign_subtree(config: object) -> py_trees.behaviour.Behaviour:
    """Sequence: Approach, face the sign with the head on it, ReadSign, head home.

    A failure half-way (no label, unreadable plate, blocked reading pose) brings the head home
    first and fails with the failed step's reason (:func:`head_home_on_failure`).

    Args:
        config: a TreeConfig.
    """
    steps = py_trees.composites.Sequence(
        name="Sign skill steps",
        memory=True,
        children=[
            approach_with_recovery(config, standoff=config.sign_standoff, name="Approach sign"),  # type: ignore[attr-defined]
            create_recovery(
                # Read from ~1.2 m: in 1280x720 frames (paper preset) rows read 100 % to 1.75 m and 91 % at
                # 2 m (bench reading); the easy preset's 960x720 frames lose long rows sooner.
                ApproachCloser(name="Face sign", landmark_key=keys.LANDMARK, fallback_key=None,
                               distance=config.sign_read_distance),  # type: ignore[attr-defined]
                spin_recovery(),
                retries=1,
            ),
            ReadSign(),
            head_home(),
        ],
    )
    return head_home_on_failure(steps, name="Sign skill")
