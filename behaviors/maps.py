"""Map images for prompts: the decision map (North up) and the facing-aligned map for notes."""

from __future__ import annotations

from typing import Any

import numpy as np

from reasonnav.types import Pose2D


def decision_map(robot: Any, snapshot: Any, trajectory: list[tuple[float, float]] | None = None) -> np.ndarray:
    """The paper's top-down map with numbered landmarks (North up), HxWx3 uint8."""
    from reasonnav.perception.map_image import render_decision_map

    return render_decision_map(robot.occupancy(), snapshot, size=768, trajectory=trajectory)


def facing_map(robot: Any, bank: Any, pose: Pose2D) -> np.ndarray | None:
    """The map rotated so that up is the robot's facing (prompt 5), or None if it cannot be drawn."""
    from reasonnav.perception import map_image

    snap = bank.snapshot(pose, robot.floor()) if bank is not None else None
    render = getattr(map_image, "render_facing_map", None)
    if render is None or snap is None:
        return None
    return render(robot.occupancy(), snap)
