"""Landmarks and the landmark memory bank (paper Sec. 3.1).

The memory bank holds the objects the tracker confirmed (doors, signs, people, elevators) and
auxiliary objects that skills look for but the decider never picks (room labels, button panels).
Frontiers are not stored: they are refreshed from the current map at each decision and merged
into a :class:`Snapshot`, whose list order is the landmark index the decider sees.
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any

from reasonnav.types import Pose2D, wrap_angle

#: RGB (0-1) per landmark category for markers (the bag's and the ROS agent's /landmarks); one
#: table so that a recording and a live robot colour the same landmark the same way.
MARKER_COLORS: dict[str, tuple[float, float, float]] = {
    "door": (0.1, 0.4, 1.0),
    "sign": (1.0, 0.55, 0.0),
    "person": (0.1, 0.8, 0.2),
    "elevator": (0.7, 0.2, 0.9),
    "frontier": (0.9, 0.9, 0.1),
    "room_label": (0.3, 0.8, 1.0),
    "button_panel": (0.9, 0.2, 0.5),
}

FRONTIER = "frontier"
DOOR = "door"
SIGN = "sign"
PERSON = "person"
ELEVATOR = "elevator"
ROOM_LABEL = "room_label"
BUTTON_PANEL = "button_panel"

#: The eight cardinal bins, in the order the paper's prompt lists them.
CARDINALS: tuple[str, ...] = (
    "North",
    "North-East",
    "East",
    "South-East",
    "South",
    "South-West",
    "West",
    "North-West",
)

#: Name of each decision category in the paper's JSON ("Visited_" is prefixed once visited).
JSON_NAMES: dict[str, str] = {
    FRONTIER: "a frontier",
    DOOR: "a door",
    SIGN: "a directions sign",
    PERSON: "a person",
    ELEVATOR: "an elevator",
}

#: Detector label -> landmark category.
DETECTOR_LABELS: dict[str, str] = {
    "door": DOOR,
    "directions sign": SIGN,
    "person": PERSON,
    "elevator": ELEVATOR,
    "room label": ROOM_LABEL,
    "button panel": BUTTON_PANEL,
}

#: Categories the decider may choose (frontiers included); others are auxiliary.
DECISION_CATEGORIES: set[str] = {FRONTIER, DOOR, SIGN, PERSON, ELEVATOR}


def register_category(category: str, json_name: str, detector_label: str | None = None) -> None:
    """Make a new landmark category known to the memory bank (used by the skill registry).

    Args:
        category: category key, e.g. ``"vending_machine"``.
        json_name: name shown in the decision JSON, e.g. ``"a vending machine"``.
        detector_label: the detector's text label for it, if it is detected.
    """
    JSON_NAMES[category] = json_name
    DECISION_CATEGORIES.add(category)
    if detector_label:
        DETECTOR_LABELS[detector_label] = category


def move_with(old: Pose2D, new: Pose2D, xy: tuple[float, float]) -> tuple[float, float]:
    """A map-frame point rigidly attached to a frame that moved from ``old`` to ``new``."""
    c, s = math.cos(old.yaw), math.sin(old.yaw)
    dx, dy = xy[0] - old.x, xy[1] - old.y
    lx, ly = c * dx + s * dy, -s * dx + c * dy
    c, s = math.cos(new.yaw), math.sin(new.yaw)
    return (new.x + c * lx - s * ly, new.y + s * lx + c * ly)


def yaw_to_cardinal(yaw: float) -> str:
    """Bin a map-frame direction (radians CCW from East) into one of the eight cardinals."""
    deg = math.degrees(yaw) % 360.0
    # East is 0 deg, North 90 deg; CARDINALS starts at North and goes clockwise.
    index = int(round(((90.0 - deg) % 360.0) / 45.0)) % 8
    return CARDINALS[index]


def cardinal_to_yaw(name: str) -> float:
    """Inverse of :func:`yaw_to_cardinal`: the bin's centre direction, radians CCW from East."""
    i = CARDINALS.index(name)
    return math.radians((90.0 - 45.0 * i) % 360.0)


def empty_directions() -> dict[str, list[str]]:
    """A sign's directions with all eight bins empty."""
    return {c: [] for c in CARDINALS}


@dataclass
class Landmark:
    """One landmark in the memory bank.

    Attributes:
        id: stable id, e.g. ``"door_7"``; frontiers get ids from their position.
        category: one of the category constants (or a registered one).
        position: (x, y, z) of the object's centre in the map frame, metres.
        floor: building floor it was seen on.
        normal: map-frame yaw the object's face points to (radians), if known.
        approach: where to stand to interact with it (facing the object), if known.
        visited: whether its skill has run on it.
        info: attached information: door ``label``; sign ``directions`` (cardinal bins);
            person ``note``; elevator ``floors``; anything a custom skill adds.
        hits: detections aggregated into it.
        last_seen: robot-clock time of the last detection, seconds.
        size: (width, height) in metres estimated from unprojected box corners.
    """

    id: str
    category: str
    position: tuple[float, float, float]
    floor: int = 0
    normal: float | None = None
    approach: Pose2D | None = None
    visited: bool = False
    info: dict[str, Any] = field(default_factory=dict)
    hits: int = 0
    last_seen: float = 0.0
    size: tuple[float, float] = (0.0, 0.0)

    @property
    def xy(self) -> tuple[float, float]:
        """(x, y) map-frame position, metres."""
        return (self.position[0], self.position[1])

    def json_name(self) -> str:
        """The paper's name for this landmark: ``a door``, ``Visited_a door_3012`` ..."""
        base = JSON_NAMES.get(self.category, f"a {self.category}")
        if not self.visited:
            return base
        if self.category == DOOR and self.info.get("label") not in (None, "", -1, -2):
            return f"Visited_{base}_{self.info['label']}"
        return f"Visited_{base}"

    def to_dict(self) -> dict[str, Any]:
        """Lossless JSON-able dict (see :meth:`from_dict`)."""
        d = asdict(self)
        d["approach"] = None if self.approach is None else list(self.approach.as_tuple())
        d["position"] = list(self.position)
        d["size"] = list(self.size)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Landmark:
        """Rebuild a landmark from :meth:`to_dict` output."""
        d = dict(d)
        d["position"] = tuple(d["position"])
        d["size"] = tuple(d.get("size", (0.0, 0.0)))
        if d.get("approach") is not None:
            d["approach"] = Pose2D(*d["approach"])
        return cls(**d)


@dataclass
class Snapshot:
    """The landmarks shown to the decider at one decision, in index order."""

    landmarks: list[Landmark]
    robot: Pose2D
    floor: int = 0

    def to_prompt_json(self, include_visited_info: bool = True) -> dict[str, dict[str, Any]]:
        """The paper's ``vlm_keypt_dict``: index -> {name, directions?, info?}.

        Args:
            include_visited_info: attach sign directions and people's notes.

        Returns:
            A dict whose keys are the string indices shown on the map image.
        """
        out: dict[str, dict[str, Any]] = {}
        for i, lm in enumerate(self.landmarks):
            entry: dict[str, Any] = {"name": lm.json_name()}
            if include_visited_info:
                if lm.category == SIGN and "directions" in lm.info:
                    entry["directions"] = {c: list(lm.info["directions"].get(c, [])) for c in CARDINALS}
                if lm.category == PERSON and lm.info.get("note"):
                    entry["info"] = lm.info["note"]
                if lm.category == ELEVATOR and lm.info.get("floors"):
                    entry["floors"] = list(lm.info["floors"])
            out[str(i)] = entry
        return out

    def prompt_json_text(self) -> str:
        """:meth:`to_prompt_json` as the text pasted into the decision prompt."""
        return json.dumps(self.to_prompt_json(), indent=1)

    def frozen(self) -> Snapshot:
        """A copy whose landmarks (and their info) are copies: the bank as it is now.

        The low-level stream keeps moving the bank's landmarks (every detection refines a
        position) while a decision call runs in its worker thread; a backend given this copy
        sees the bank as it was when the decision began, whatever the host's speed, so an
        episode does not depend on how the threads happened to interleave.
        """
        lms = [replace(lm, info=copy.deepcopy(lm.info)) for lm in self.landmarks]
        return Snapshot(landmarks=lms, robot=self.robot, floor=self.floor)

    def unvisited_indices(self) -> list[int]:
        """Indices the decider may choose."""
        return [i for i, lm in enumerate(self.landmarks) if not lm.visited]


class MemoryBank:
    """Confirmed landmarks with stable ids, per floor.

    Objects are added by the tracker (:meth:`upsert`), updated by skills (:meth:`attach`,
    :meth:`mark_visited`) and cleared when the robot changes floor (:meth:`reset`).
    """

    def __init__(self) -> None:
        self._items: dict[str, Landmark] = {}
        self._counters: dict[str, int] = {}
        self.frontiers: list[Landmark] = []
        self.visited_frontiers: list[tuple[float, float]] = []
        self.hidden_categories: set[str] = set()
        #: The robot's SLAM (``keyframe_pose(id)``, ``anchor_keyframe(xy)``, ``revision``), or None:
        #: landmarks are then anchored to keyframes and follow them when the pose graph is optimised.
        self.anchor_source: Any = None
        self._anchors: dict[str, tuple[int, Pose2D]] = {}  # id -> (keyframe, its pose when last placed)
        self._anchor_revision = -1

    # -- objects ---------------------------------------------------------------------------
    def new_id(self, category: str) -> str:
        """A fresh stable id for a category, e.g. ``door_3``."""
        n = self._counters.get(category, 0)
        self._counters[category] = n + 1
        return f"{category}_{n}"

    def upsert(self, landmark: Landmark) -> Landmark:
        """Add a landmark or replace the one with the same id; returns the stored object.

        With an :attr:`anchor_source`, a new landmark is anchored to its current keyframe.
        """
        self._items[landmark.id] = landmark
        if self.anchor_source is not None and landmark.id not in self._anchors:
            self._anchor(landmark)
        return landmark

    def _anchor(self, lm: Landmark) -> None:
        kf = self.anchor_source.anchor_keyframe(lm.xy)
        pose = None if kf is None else self.anchor_source.keyframe_pose(kf)
        if pose is not None:
            self._anchors[lm.id] = (kf, pose)

    def get(self, landmark_id: str) -> Landmark:
        """The landmark with this id (frontiers included); KeyError if unknown."""
        if landmark_id in self._items:
            return self._items[landmark_id]
        for f in self.frontiers:
            if f.id == landmark_id:
                return f
        raise KeyError(f"no landmark {landmark_id!r} in the memory bank")

    def remove(self, landmark_id: str) -> None:
        """Forget a landmark (e.g. a person who walked away)."""
        self._items.pop(landmark_id, None)

    def objects(self, category: str | None = None, floor: int | None = None) -> list[Landmark]:
        """Stored objects, optionally of one category / floor, in id-creation order."""
        return [
            lm
            for lm in self._items.values()
            if (category is None or lm.category == category) and (floor is None or lm.floor == floor)
        ]

    def nearest(self, category: str, xy: tuple[float, float], max_dist: float = math.inf) -> Landmark | None:
        """The stored object of ``category`` closest to ``xy`` within ``max_dist`` metres."""
        best, best_d = None, max_dist
        for lm in self.objects(category):
            d = math.hypot(lm.position[0] - xy[0], lm.position[1] - xy[1])
            if d <= best_d:
                best, best_d = lm, d
        return best

    def attach(self, landmark_id: str, **info: Any) -> None:
        """Attach information to a landmark (label, directions, note, floors ...)."""
        self.get(landmark_id).info.update(info)

    def mark_visited(self, landmark_id: str) -> None:
        """Mark a landmark visited; a visited frontier's position is remembered."""
        lm = self.get(landmark_id)
        lm.visited = True
        if lm.category == FRONTIER:
            self.visited_frontiers.append(lm.xy)

    def set_frontiers(self, frontiers: list[tuple[float, float]], floor: int = 0, suppress_radius: float = 1.0) -> None:
        """Replace the frontier landmarks from the current map.

        Frontiers within ``suppress_radius`` metres of one already visited are dropped, so a
        frontier the robot went to and scanned is not offered again.
        """
        out = []
        for x, y in frontiers:
            if any(math.hypot(x - vx, y - vy) < suppress_radius for vx, vy in self.visited_frontiers):
                continue
            out.append(
                Landmark(id=f"frontier_{x:.2f}_{y:.2f}", category=FRONTIER, position=(x, y, 0.0), floor=floor)
            )
        self.frontiers = out

    def reset(self) -> None:
        """Forget everything (new floor: the paper resets SLAM and landmark maps)."""
        self._items.clear()
        self._anchors.clear()
        self.frontiers = []
        self.visited_frontiers = []

    # -- anchoring to SLAM keyframes -----------------------------------------------------------
    def reanchor(self) -> dict[str, tuple[Pose2D, Pose2D]]:
        """Move anchored landmarks with their keyframes; anchor new ones (to SLAM's newest keyframe).

        A landmark's position (and normal, approach pose) is kept in the frame of the keyframe it is
        anchored to: when the pose graph moves that keyframe from pose A to pose B, the landmark is
        moved by B (+) A^-1. Call it once per perception frame (the tracker does); it costs nothing
        when the graph has not changed.

        Returns:
            ``{landmark id: (keyframe pose before, keyframe pose after)}`` for every moved landmark.
        """
        src = self.anchor_source
        moved: dict[str, tuple[Pose2D, Pose2D]] = {}
        if src is None:
            return moved
        revision = int(getattr(src, "revision", 0))
        if revision != self._anchor_revision:
            self._anchor_revision = revision
            for lid, (kf, old) in list(self._anchors.items()):
                lm = self._items.get(lid)
                new = src.keyframe_pose(kf)
                if lm is None or new is None:
                    self._anchors.pop(lid, None)
                    continue
                if new != old:
                    lm.position = (*move_with(old, new, lm.position[:2]), lm.position[2])
                    if lm.normal is not None:
                        lm.normal = wrap_angle(lm.normal + new.yaw - old.yaw)
                    if lm.approach is not None:
                        ax, ay = move_with(old, new, (lm.approach.x, lm.approach.y))
                        lm.approach = Pose2D(ax, ay, wrap_angle(lm.approach.yaw + new.yaw - old.yaw))
                    self._anchors[lid] = (kf, new)
                    moved[lid] = (old, new)
        for lid, lm in self._items.items():
            if lid not in self._anchors:
                self._anchor(lm)
        return moved

    def anchor_of(self, landmark_id: str) -> int | None:
        """The keyframe a landmark is anchored to, or None."""
        a = self._anchors.get(landmark_id)
        return None if a is None else a[0]

    # -- decisions -------------------------------------------------------------------------
    def snapshot(self, robot: Pose2D, floor: int = 0) -> Snapshot:
        """Decision landmarks in index order: objects (creation order), then frontiers.

        Categories in :attr:`hidden_categories` (the No Signs/People ablation) are left out.
        """
        items = [
            lm
            for lm in self._items.values()
            if lm.category in DECISION_CATEGORIES and lm.category not in self.hidden_categories
        ]
        items += [f for f in self.frontiers if FRONTIER not in self.hidden_categories]
        return Snapshot(landmarks=items, robot=robot, floor=floor)

    # -- persistence -----------------------------------------------------------------------
    def to_json(self) -> str:
        """Lossless JSON text (for logs and replay)."""
        return json.dumps(
            {
                "items": [lm.to_dict() for lm in self._items.values()],
                "counters": self._counters,
                "frontiers": [lm.to_dict() for lm in self.frontiers],
                "visited_frontiers": [list(p) for p in self.visited_frontiers],
                "hidden_categories": sorted(self.hidden_categories),
            }
        )

    @classmethod
    def from_json(cls, text: str) -> MemoryBank:
        """Rebuild a memory bank from :meth:`to_json` output."""
        d = json.loads(text)
        bank = cls()
        for item in d["items"]:
            lm = Landmark.from_dict(item)
            bank._items[lm.id] = lm
        bank._counters = dict(d["counters"])
        bank.frontiers = [Landmark.from_dict(f) for f in d["frontiers"]]
        bank.visited_frontiers = [tuple(p) for p in d["visited_frontiers"]]
        bank.hidden_categories = set(d["hidden_categories"])
        return bank
