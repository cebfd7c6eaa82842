"""Approach: drive to the chosen landmark's approach pose (the first step of every skill)."""

from __future__ import annotations

import math

from reasonnav.behaviors import keys
from reasonnav.behaviors.geometry import approach_pose, first_clear, free_spot_near
from reasonnav.behaviors.navigate import NavigateBehaviour
from reasonnav.perception.landmarks import Landmark
from reasonnav.types import Pose2D


class Approach(NavigateBehaviour):
    """Navigate to the landmark named on the blackboard (``landmark`` key by default).

    Doors, signs, people and elevators: stand ``standoff`` metres in front of the object, facing
    it (along its face normal when perception estimated one). Frontiers: drive to the frontier.

    Args:
        name: node name.
        standoff: metres in front of the object.
        tolerance: goal tolerance, metres (None: config.approach_tolerance).
        landmark_key: blackboard key holding the landmark id.
    """

    NEEDS = ("robot", "bank")

    def __init__(
        self, name: str = "Approach", standoff: float = 1.5, tolerance: float | None = None,
        landmark_key: str = keys.LANDMARK,
    ) -> None:
        self.landmark_key = landmark_key
        self.READS = (landmark_key, keys.LANDMARK_XY)
        super().__init__(name=name, tolerance=tolerance)
        self.standoff = standoff
        self._attempt = 0
        self._last: str | None = None

    #: (extra stand-off m, lateral shift m) tried in turn when the same landmark is approached
    #: again after a failure (a recovery retry): a person or an obstacle may hold the first pose.
    CANDIDATES: tuple[tuple[float, float], ...] = ((0.0, 0.0), (0.0, -0.6), (0.0, 0.6), (0.5, 0.0))

    def initialise(self) -> None:
        """Count retries on the same landmark, then start navigating."""
        lm_id = self.read(self.landmark_key)
        self._attempt = self._attempt + 1 if lm_id is not None and lm_id == self._last else 0
        self._last = lm_id
        super().initialise()

    def succeeded(self) -> None:
        """Forget the retry count once the approach worked."""
        self._last = None

    def compute_goal(self) -> Pose2D | str:
        """The approach pose of the landmark (shifted on retries)."""
        lm_id = self.read(self.landmark_key)
        lm = self.landmark(self.landmark_key)
        xy = self.read(keys.LANDMARK_XY)
        if lm is None and str(lm_id).startswith("frontier_") and xy is not None and self.landmark_key == keys.LANDMARK:
            # Frontiers are re-extracted every second (new ids): go to the place that was chosen.
            lm = Landmark(id=str(lm_id), category="frontier", position=(float(xy[0]), float(xy[1]), 0.0))
        if lm is None:
            return f"no landmark {lm_id!r} in the memory bank"
        grid = self.robot.occupancy()
        if lm.category == "frontier":
            # Aim at seen free space next to the frontier, never at a cell against an unmapped wall.
            spot = free_spot_near(grid, lm.xy[0], lm.xy[1])
            if spot is not None:
                lm = Landmark(id=lm.id, category=lm.category, position=(spot[0], spot[1], 0.0))
        pose = approach_pose(lm, self.robot.pose(), self.standoff)
        candidates = []
        for extra, lateral in self.CANDIDATES:
            # Shift in the frame of the approach pose (x toward the landmark, y to its left).
            c, s = math.cos(pose.yaw), math.sin(pose.yaw)
            x = pose.x - extra * c - lateral * s
            y = pose.y - extra * s + lateral * c
            yaw = pose.yaw if lm.category == "frontier" else math.atan2(lm.xy[1] - y, lm.xy[0] - x)
            candidates.append(Pose2D(x, y, yaw))
        # Skip poses the robot's own map shows blocked (a person standing there, a wall).
        return first_clear(grid, candidates, self._attempt)
