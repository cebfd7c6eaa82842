"""Pieces shared by the skill subtrees."""

from __future__ import annotations

import py_trees

from reasonnav.behaviors.approach import Approach
from reasonnav.behaviors.pan_tilt import PanTilt
from reasonnav.behaviors.recovery import create_recovery, spin_recovery


def approach_with_recovery(config: object, standoff: float, tolerance: float | None = None,
                           name: str = "Approach") -> py_trees.behaviour.Behaviour:
    """Approach the chosen landmark, retried after a recovery spin (``config.nav_retries`` times)."""
    return create_recovery(
        Approach(name=name, standoff=standoff, tolerance=tolerance),
        spin_recovery(),
        retries=int(config.nav_retries),  # type: ignore[attr-defined]
    )


def head_home(name: str = "Head home") -> py_trees.behaviour.Behaviour:
    """Return the head to straight ahead; never fails the skill."""
    return py_trees.decorators.FailureIsSuccess(name=f"{name} (best effort)", child=PanTilt(name=name))
