"""Frontier skill (exploration): go to the frontier and turn 360 degrees (paper Sec. 3.2)."""

from __future__ import annotations

import py_trees

from reasonnav.behaviors.scan360 import Scan360
from reasonnav.skills.common import approach_with_recovery, head_home


def create_frontier_subtree(config: object) -> py_trees.behaviour.Behaviour:
    """Sequence: approach the frontier (with recovery), head straight, Scan360.

    Args:
        config: a TreeConfig (frontier_tolerance, nav_retries, scan_steps, dwell).
    """
    return py_trees.composites.Sequence(
        name="Frontier skill",
        memory=True,
        children=[
            approach_with_recovery(config, standoff=0.0, tolerance=config.frontier_tolerance,  # type: ignore[attr-defined]
                                   name="Go to frontier"),
            head_home(),
            Scan360(steps=config.scan_steps, dwell=0.4),  # type: ignore[attr-defined]
        ],
    )
