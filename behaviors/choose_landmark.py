"""ChooseLandmark: the decision node (paper Sec. 3.1, prompt 1).

Refreshes the frontiers from the current map, takes a snapshot of the memory bank, renders the
map image, and asks the backend for an index in a future while the tree keeps ticking. An index
out of range or of a visited landmark is re-asked (bounded) and then replaced by the closest
unvisited landmark; a BackendError hands the decision to the fallback backend (or the closest
landmark). Every decision and recovery is logged with its prompt, snapshot JSON and image path,
and every decision with its ``source``: ``vlm``, ``offline``, ``closest`` / ``random`` (the
ablations' baselines) or ``fallback:<baseline>`` with the ``error`` that caused it.
"""

from __future__ import annotations

import math
from typing import Any

from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.backend_call import PendingCall
from reasonnav.behaviors.base import RobotBehaviour
from reasonnav.behaviors.maps import decision_map
from reasonnav.perception.landmarks import Snapshot
from reasonnav.vlm.base import BackendError
from reasonnav.vlm.policy import decision_source

#: Frontier thinning for a decider that reads the map picture (a VLM): frontiers shorter than
#: this many metres are dropped and midpoints closer than VLM_FRONTIER_MERGE metres merged into the
#: longest one, so the picture is not crowded by dozens of tiny frontiers. The offline reasoner
#: reads positions, not the picture, and keeps every frontier.
VLM_FRONTIER_MIN_SIZE = 1.0
VLM_FRONTIER_MERGE = 2.0


def thin_frontiers(fronts: list[Any], merge_radius: float) -> list[tuple[float, float]]:
    """Frontier midpoints, longest first, dropping any within ``merge_radius`` metres of one kept."""
    kept: list[tuple[float, float]] = []
    for f in sorted(fronts, key=lambda f: -float(f.size)):
        if all(math.dist(f.midpoint, k) > merge_radius for k in kept):
            kept.append(tuple(f.midpoint))
    return kept


def refresh_frontiers(robot: Any, bank: Any, min_size: float = 0.5, merge_radius: float = 0.0) -> int:
    """Recompute frontier landmarks from the robot's current map; returns how many there are.

    Args:
        robot: the Robot.
        bank: the memory bank.
        min_size: metres; shorter frontiers are dropped.
        merge_radius: metres; > 0 merges frontiers whose midpoints are closer (:func:`thin_frontiers`).
    """
    from reasonnav.perception.frontiers import extract_frontiers

    pose = robot.pose()
    fronts = extract_frontiers(robot.occupancy(), (pose.x, pose.y), robot_radius=0.3, min_size=min_size)
    points = thin_frontiers(fronts, merge_radius) if merge_radius > 0 else [f.midpoint for f in fronts]
    bank.set_frontiers(points, floor=robot.floor())
    return len(bank.frontiers)


def closest_unvisited(snapshot: Snapshot) -> int | None:
    """Index of the unvisited landmark closest to the robot (straight line), or None."""
    best, best_d = None, math.inf
    for i in snapshot.unvisited_indices():
        d = snapshot.robot.distance_to(snapshot.landmarks[i].xy)
        if d < best_d:
            best, best_d = i, d
    return best


def save_png(image: Any, path: Any) -> None:
    """Write an RGB image (via the perception renderer's writer when present, else OpenCV)."""
    try:
        from reasonnav.perception.map_image import save_png as _save

        _save(image, path)
    except ImportError:
        import cv2

        cv2.imwrite(str(path), image[:, :, ::-1])


class ChooseLandmark(RobotBehaviour):
    """Pick the next landmark; write its id to ``landmark``.

    FAILURE (nothing written) when the snapshot has nothing to choose from: the root then scans
    in place to find landmarks.

    Args:
        name: node name.
        trajectory: optional list the runner appends (x, y) to, drawn on the map image.
    """

    READS = (keys.GOAL, keys.GOAL_ROOM, keys.DECISIONS)
    WRITES = (keys.LANDMARK, keys.LANDMARK_XY, keys.DECISIONS)
    NEEDS = ("robot", "bank", "backend")

    def __init__(self, name: str = "ChooseLandmark", trajectory: list[tuple[float, float]] | None = None) -> None:
        super().__init__(name=name)
        self.trajectory = trajectory
        self.snapshot: Snapshot | None = None
        self._frozen: Snapshot | None = None
        self.image: Any = None
        self.image_path: str | None = None
        self._call: PendingCall | None = None
        self._asks = 0
        self._using_fallback = False
        self._fallback_error = ""
        self.target = ""
        self._drawn_from: tuple[Any, Any] | None = None

    def setup(self, **kwargs: Any) -> None:
        """Also take the runner's ``trajectory`` list when given."""
        super().setup(**kwargs)
        if kwargs.get("trajectory") is not None:
            self.trajectory = kwargs["trajectory"]

    def initialise(self) -> None:
        """Refresh frontiers, snapshot, render, and start the decision call."""
        self._call = None
        self._asks = 0
        self._using_fallback = False
        self._fallback_error = ""
        self._drawn_from = None
        if getattr(self.backend, "reads_map_image", False):  # a VLM: keep the picture legible
            refresh_frontiers(self.robot, self.bank, VLM_FRONTIER_MIN_SIZE, VLM_FRONTIER_MERGE)
        else:
            refresh_frontiers(self.robot, self.bank)
        self.snapshot = self.bank.snapshot(self.robot.pose(), self.robot.floor())
        # What the backend is given: the bank as it is now, not as the stream moves it meanwhile.
        self._frozen = self.snapshot.frozen()
        if not self.snapshot.unvisited_indices() and not (self.config.allow_visited and self.snapshot.landmarks):
            return
        self.target = keys.target_text(self.read(keys.GOAL), self.read(keys.GOAL_ROOM))
        self.image = None
        self.image_path = None
        if self.config.use_map_image or not self.config.use_json:
            try:
                self.image = decision_map(self.robot, self.snapshot, self.trajectory)
            except ImportError as exc:
                self.log.write("error", leaf=self.name, error=f"map image unavailable: {exc}")
            if self.image is not None and self.log.folder is not None:
                n = int(self.read(keys.DECISIONS, 0) or 0)
                path = self.log.folder / "decisions" / f"decision_{n:03d}.png"
                path.parent.mkdir(parents=True, exist_ok=True)
                save_png(self.image, path)
                self.image_path = str(path)
                # What the picture was drawn from, to draw the offline reasoner's belief into it later.
                self._drawn_from = (self.robot.occupancy(), list(self.trajectory or []) or None)
        # A backend that reasons over the robot's own map (the offline reasoner's path distances).
        give_context = getattr(self.backend, "set_context", None)
        if callable(give_context):
            give_context(grid=self.robot.occupancy(), robot=self.robot.pose())
        self._ask(self.backend)

    def _ask(self, backend: Any) -> None:
        self._asks += 1
        image = self.image if self.config.use_map_image else None
        if not self.config.use_json:
            image = self.image
        self._call = PendingCall(
            backend.choose_landmark,
            (self.target, self._frozen, image, self.config.use_json),
            self.now(),
            self.config.decision_latency,
            self.calls,
        )

    def update(self) -> Status:
        """Poll the decision; validate it; recover when needed."""
        if self.snapshot is None or self._call is None:
            # An empty bank (the episode's start, or all visited) is the normal look-around case,
            # not a leaf failure: the parent Selector turns the robot around.
            self.feedback_message = "no landmarks to choose from: looking around"
            self.log.write("look_around", leaf=self.name, reason="no unvisited landmark in the memory bank")
            return Status.FAILURE
        if not self._call.ready(self.now()):
            return Status.RUNNING
        call, self._call = self._call, None
        try:
            choice = call.result()
        except BackendError as exc:
            self.log.write("recovery", leaf=self.name, problem=f"backend error: {exc}",
                           used=getattr(self.fallback, "name", "closest"))
            self._fallback_error = str(exc)
            if self.fallback is not None and not self._using_fallback:
                self._using_fallback = True
                self._ask(self.fallback)
                return Status.RUNNING
            return self._commit(closest_unvisited(self.snapshot), "closest (backend failed)", None,
                                source="fallback:closest", error=str(exc))
        index = choice.index
        n = len(self.snapshot.landmarks)
        ok = isinstance(index, int) and 0 <= index < n
        if ok and self.snapshot.landmarks[index].visited and not self.config.allow_visited:
            ok = False
        if not ok:
            problem = f"index {index!r} is {'visited' if isinstance(index, int) and 0 <= index < n else 'invalid'}"
            if self._asks <= self.config.max_reasks:
                self.log.write("recovery", leaf=self.name, problem=problem, used="re-ask", record=choice.record)
                self._ask(self.fallback if self._using_fallback else self.backend)
                return Status.RUNNING
            fixed = closest_unvisited(self.snapshot)
            self.log.write("recovery", leaf=self.name, problem=problem, used="closest", index=fixed)
            return self._commit(fixed, f"{choice.reasoning}\n[recovery: {problem}; closest used]", choice.record,
                                source="fallback:closest", error=problem)
        if self._using_fallback:
            return self._commit(index, choice.reasoning, choice.record,
                                source=f"fallback:{getattr(choice.record, 'backend', 'closest')}",
                                error=self._fallback_error)
        return self._commit(index, choice.reasoning, choice.record)

    def _commit(self, index: int | None, reasoning: str, record: Any, source: str | None = None,
                error: str = "") -> Status:
        """Write the decision; ``source`` (default: from the record) says who made it, ``error`` why not the VLM."""
        if index is None:
            return self.fail("no unvisited landmark")
        if source is None:
            source = decision_source(record)
            error = str(getattr(record, "error", "") or "") if source.startswith("fallback:") else ""
        lm = self.snapshot.landmarks[index]  # type: ignore[union-attr]
        if source == "offline":
            self._draw_belief()
        n = int(self.read(keys.DECISIONS, 0) or 0)
        self.bb.set(keys.DECISIONS, n + 1)
        self.bb.set(keys.LANDMARK, lm.id)
        self.bb.set(keys.LANDMARK_XY, lm.xy)
        self.log.write(
            "decision",
            n=n,
            target=self.target,
            index=index,
            landmark=lm.id,
            category=lm.category,
            position=lm.position,
            reasoning=reasoning,
            snapshot=self.snapshot.to_prompt_json() if self.snapshot else {},
            image=self.image_path,
            record=record,
            backend=getattr(record, "backend", "closest") if record is not None else "closest",
            source=source,
            error=error,
        )
        self.feedback_message = f"[{index}] {lm.id}"
        return Status.SUCCESS

    def _draw_belief(self) -> None:
        """Redraw the saved decision picture with the offline reasoner's goal-likelihood map tinted in."""
        belief = getattr(self.backend, "last_belief", None)
        if belief is None or self.image is None or self.image_path is None or self._drawn_from is None:
            return
        from reasonnav.vlm.belief import draw_on_decision_map

        grid, trajectory = self._drawn_from
        save_png(draw_on_decision_map(self.image, belief, grid, self.snapshot, trajectory), self.image_path)

    def terminate(self, new_status: Status) -> None:
        """Interrupted: stop waiting for the decision."""
        if new_status == Status.INVALID and self._call is not None:
            self._call.abandon()
        self._call = None
