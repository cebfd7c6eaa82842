"""The paper's No-VLM ablations: choose the closest or a random unvisited landmark.

Reading and dialogue are delegated to the offline backend, so only the decision differs.
"""

from __future__ import annotations

import math
import random
import threading
import time

import numpy as np

from reasonnav.perception.landmarks import Snapshot
from reasonnav.types import OccupancyGrid, Pose2D
from reasonnav.vlm.base import BackendError, CallRecord, Choice, InteractionChoice, LabelReading, Note, SignReading
from reasonnav.vlm.offline import OfflineBackend
from reasonnav.vlm.reasoner import PathDistances


class _Delegating:
    """Reading and dialogue calls answered by an :class:`OfflineBackend` (records renamed)."""

    name = "baseline"

    def __init__(self, reader: OfflineBackend | None = None) -> None:
        self.reader = reader or OfflineBackend()
        self._grid: OccupancyGrid | None = None
        self._robot: Pose2D | None = None
        self._lock = threading.Lock()

    def set_context(
        self, grid: OccupancyGrid | None = None, robot: Pose2D | None = None, target_floor: int | None = None
    ) -> None:
        """Give the map for path distances and the robot pose (``target_floor`` is ignored here)."""
        self._grid = grid
        self._robot = robot
        self.reader.set_context(grid=grid, robot=robot, target_floor=target_floor)

    def _rename(self, rec: CallRecord) -> CallRecord:
        rec.backend = self.name
        return rec

    def read_label(self, image: np.ndarray) -> LabelReading:
        """Prompt 2 via the offline reader."""
        out = self.reader.read_label(image)
        self._rename(out.record)
        return out

    def read_sign(self, image: np.ndarray) -> SignReading:
        """Prompt 3 via the offline reader."""
        out = self.reader.read_sign(image)
        self._rename(out.record)
        return out

    def choose_interaction(self, goal: str | None, learned_info: str) -> InteractionChoice:
        """Prompt 4 via the offline rules."""
        out = self.reader.choose_interaction(goal, learned_info)
        self._rename(out.record)
        return out

    def write_note(self, goal: str, robot_facing: str, map_image: np.ndarray | None, conversation: str) -> Note:
        """Prompt 5 via the offline rules."""
        out = self.reader.write_note(goal, robot_facing, map_image, conversation)
        self._rename(out.record)
        return out

    def _unvisited(self, snapshot: Snapshot) -> list[int]:
        free = snapshot.unvisited_indices()
        if not free:
            raise BackendError(f"{self.name}: choose_landmark: every landmark in the snapshot is visited")
        return free

    def _record(self, target: str, snapshot: Snapshot, reasoning: str, t0: float) -> CallRecord:
        return CallRecord(
            kind="choose_landmark",
            backend=self.name,
            model=self.name,
            prompt=[{"role": "user", "content": f"target={target!r}; landmarks={len(snapshot.landmarks)}"}],
            response=[reasoning],
            latency_s=time.perf_counter() - t0,
        )


class ClosestBackend(_Delegating):
    """No-VLM ablation: the closest unvisited landmark by path distance (Euclidean without a map)."""

    name = "closest"

    def choose_landmark(
        self, target: str, snapshot: Snapshot, map_image: np.ndarray | None, use_json: bool = True
    ) -> Choice:
        """Closest unvisited landmark (ties: lowest index)."""
        t0 = time.perf_counter()
        free = self._unvisited(snapshot)
        robot = self._robot or snapshot.robot
        if self._grid is not None:
            paths = PathDistances(self._grid, (robot.x, robot.y))

            def dist(i: int) -> float:
                d = paths.to(snapshot.landmarks[i].xy)
                return d if math.isfinite(d) else 1e6 + robot.distance_to(snapshot.landmarks[i].xy)
        else:

            def dist(i: int) -> float:
                return robot.distance_to(snapshot.landmarks[i].xy)

        index = min(free, key=lambda i: (dist(i), i))
        reasoning = (
            f"Landmark {index} is the closest unvisited landmark ({dist(index):.1f} m). Chosen landmark: [{index}]"
        )
        return Choice(index=index, reasoning=reasoning, record=self._record(target, snapshot, reasoning, t0))


class RandomBackend(_Delegating):
    """No-VLM ablation: a uniformly random unvisited landmark (seeded)."""

    name = "random"

    def __init__(self, seed: int = 0, reader: OfflineBackend | None = None) -> None:
        super().__init__(reader)
        self.seed = seed
        self._rng = random.Random(seed)

    def choose_landmark(
        self, target: str, snapshot: Snapshot, map_image: np.ndarray | None, use_json: bool = True
    ) -> Choice:
        """A random unvisited landmark."""
        t0 = time.perf_counter()
        free = self._unvisited(snapshot)
        with self._lock:
            index = self._rng.choice(free)
        reasoning = f"Landmark {index} was drawn at random among {len(free)} unvisited. Chosen landmark: [{index}]"
        return Choice(index=index, reasoning=reasoning, record=self._record(target, snapshot, reasoning, t0))
