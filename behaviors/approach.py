"""Approach: drive to the chosen landmark's approach pose (the first step of every skill)."""

from __future__ import annotations

import math

from reasonnav.behaviors import keys
from reasonnav.behaviors.geometry import approach_pose, first_clear, free_spot_near, is_clear, sees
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

    #: Where else to look at an object on a wall from, when the pose above lies where the robot's own
    #: map shows no free space or a wall in between (an object first seen from inside a doorway gets
    #: its normal pointing into the room, whose far wall may lie nearer than the stand-off): the same
    #: side, closer in steps of ``STEP`` down to ``NEAREST`` metres, then the other side of the object.
    NEAREST: float = 0.6
    STEP: float = 0.1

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
        chosen = first_clear(grid, candidates, self._attempt)
        if lm.normal is None or lm.category in ("frontier", "person") or sees(grid, chosen.x, chosen.y, lm.xy):
            return chosen
        better = self.seen_alternative(grid, lm)
        if better is None:
            return chosen
        self.log.write("approach_moved", leaf=self.name, landmark=lm.id, planned=chosen, goal=better,
                       reason="the stand-off pose is not in free space the robot has seen, or a wall is between")
        return better

    def seen_alternative(self, grid: object, lm: Landmark) -> Pose2D | None:
        """The first pose in front of ``lm`` (closer, then on its other side) that is clear and sees it.

        Args:
            grid: the robot's own occupancy grid.
            lm: a landmark with a face normal.

        Returns:
            The pose, facing the landmark, or None when none qualifies.
        """
        assert lm.normal is not None
        x, y = lm.xy
        n = max(0, int(math.floor((self.standoff - self.NEAREST) / self.STEP + 1e-9)))
        closer = [self.standoff - k * self.STEP for k in range(1, n + 1)]
        options = [(float(lm.normal), d) for d in closer]
        options += [(float(lm.normal) + math.pi, d) for d in (self.standoff, *closer)]
        for direction, dist in options:
            px, py = x + dist * math.cos(direction), y + dist * math.sin(direction)
            if is_clear(grid, px, py) and sees(grid, px, py, lm.xy):  # type: ignore[arg-type]
                return Pose2D(px, py, math.atan2(y - py, x - px))
        return None
