"""Cue models for the offline reasoner: each reads one kind of evidence from the snapshot.

A cue model is a small class with a ``name``, a ``trust`` weight and an ``observe(ctx)`` method
that turns the snapshot (a :class:`CueContext`) into :class:`Evidence`: what that kind of evidence
says about where the goal is. Every piece of evidence may carry

* a ``field``: log-likelihood over map points, added (times ``trust``) to the goal-likelihood map
  (:class:`reasonnav.vlm.belief.BeliefMap`);
* a ``heading`` (a direction to follow), a ``spot`` (a predicted goal position) or ``ruled_out``
  landmarks, which the decision (:class:`reasonnav.vlm.reasoner.SymbolicReasoner`) uses;
* ``informative`` landmarks: ones whose reading would narrow the belief (a staff directory for a
  name goal).

``trust`` says how far a cue is believed: a sign outranks a person's note (a note can be a lie).
Cue models register themselves with :func:`register_cue`; the reasoner runs every registered cue
(:func:`default_cues`), so a user adds a cue with a new module that calls :func:`register_cue`
and is imported, without touching the other cues.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from dataclasses import field as _field
from typing import Any, ClassVar

import numpy as np

from reasonnav.labels import RoomLabel, parse_label
from reasonnav.perception.landmarks import DOOR, Landmark
from reasonnav.types import OccupancyGrid, Pose2D, wrap_angle

__all__ = [
    "Cue",
    "CueContext",
    "Evidence",
    "Heading",
    "default_cues",
    "read_doors",
    "register_cue",
    "registered_cues",
    "unregister_cue",
]

#: A log-likelihood over map points: ``field(xs, ys)`` for arrays of x and y (metres, map frame)
#: returns an array of the same shape, roughly in [-1, 1] per unit of trust.
Field = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass
class Heading:
    """A direction to follow: from a sign (with the row's number range), a note or the numbering.

    Attributes:
        origin: (x, y) the direction starts at, metres.
        yaw: map-frame direction, radians.
        source: ``sign``, ``note``, ``numbering`` or ``elevator``.
        span: the sign row's number range, if any.
        what: words for the reasoning ("the North from sign 3").
    """

    origin: tuple[float, float]
    yaw: float
    source: str
    span: tuple[int, int] | None
    what: str

    def progress(self, xy: tuple[float, float]) -> float:
        """Metres along the direction from its origin."""
        return (xy[0] - self.origin[0]) * math.cos(self.yaw) + (xy[1] - self.origin[1]) * math.sin(self.yaw)

    def lateral(self, xy: tuple[float, float]) -> float:
        """Metres off the line through the origin along the direction."""
        return abs(-(xy[0] - self.origin[0]) * math.sin(self.yaw) + (xy[1] - self.origin[1]) * math.cos(self.yaw))


@dataclass
class Evidence:
    """What one cue says about the goal (see the module docstring).

    Attributes:
        cue: the cue model's name.
        kind: what the evidence is, for the decision (``sign``, ``spot``, ``heading``, ...).
        trust: weight of its field in the belief, 0-1.
        text: one clause for the decision's reasoning.
        field: log-likelihood over map points, or None.
        heading: a direction to follow, or None.
        spot: a predicted goal position (x, y), metres, or None.
        ruled_out: landmark indices that cannot be (or hold) the goal.
        landmark: the landmark the evidence came from (sign, person), or None.
        informative: landmark index -> how much reading it would tell (0-1).
        data: anything else the decision may use.
    """

    cue: str
    kind: str
    trust: float
    text: str
    field: Field | None = None
    heading: Heading | None = None
    spot: tuple[float, float] | None = None
    ruled_out: set[int] = _field(default_factory=set)
    landmark: int | None = None
    informative: dict[int, float] = _field(default_factory=dict)
    data: dict[str, Any] = _field(default_factory=dict)


@dataclass
class CueContext:
    """The snapshot as cue models see it.

    Attributes:
        target: the goal as given (a room label or a name).
        goal: the goal's parsed label (None for a name).
        lms: the snapshot's landmarks in index order.
        robot: the robot pose.
        floor: the robot's floor (0 when not given).
        target_floor: the goal's floor when known (from its label or a person), else None.
        grid: the robot's occupancy map, or None.
        dist: path distance (metres) from the robot to a point over the map.
        candidates: indices of the landmarks the decision may choose.
    """

    target: str
    goal: RoomLabel | None
    lms: list[Landmark]
    robot: Pose2D
    floor: int
    target_floor: int | None
    grid: OccupancyGrid | None
    dist: Callable[[tuple[float, float]], float]
    candidates: list[int]

    @property
    def name(self) -> str:
        """The goal as printed in the reasoning."""
        return str(self.target).strip()


class Cue:
    """Base of the cue models: a name, a trust weight, and :meth:`observe`.

    Args:
        trust: how far the cue is believed (0-1); the class default when None.
    """

    name: ClassVar[str] = "cue"
    default_trust: ClassVar[float] = 0.5

    def __init__(self, trust: float | None = None) -> None:
        self.trust = self.default_trust if trust is None else float(trust)

    def observe(self, ctx: CueContext) -> list[Evidence]:
        """Evidence from the snapshot (empty when the cue has nothing to say)."""
        raise NotImplementedError

    def evidence(self, kind: str, text: str, **kwargs: Any) -> Evidence:
        """An :class:`Evidence` of this cue with its trust."""
        return Evidence(self.name, kind, self.trust, text, **kwargs)


_REGISTRY: dict[str, type[Cue]] = {}


def register_cue(cls: type[Cue]) -> type[Cue]:
    """Class decorator: add a cue model to the registry (a later class of the same name replaces it)."""
    if not (isinstance(cls, type) and issubclass(cls, Cue)):
        raise TypeError(f"register_cue: {cls!r} is not a Cue subclass")
    _REGISTRY[cls.name] = cls
    return cls


def unregister_cue(name: str) -> None:
    """Remove a cue model from the registry (KeyError when none has that name)."""
    _load_builtin()
    del _REGISTRY[name]


def registered_cues() -> dict[str, type[Cue]]:
    """Registered cue classes by name, in registration order (the built-in ones first)."""
    _load_builtin()
    return dict(_REGISTRY)


def default_cues(
    trust: dict[str, float] | None = None, params: dict[str, dict[str, Any]] | None = None
) -> list[Cue]:
    """One instance of every registered cue.

    Args:
        trust: trust overrides by cue name.
        params: extra constructor arguments by cue name (e.g. ``{"gradient": {"max_gradient": 2.0}}``).
    """
    trust, params = trust or {}, params or {}
    unknown = sorted(set(trust) - set(registered_cues()))
    if unknown:
        raise ValueError(f"unknown cue(s) {', '.join(unknown)}; registered: {', '.join(registered_cues())}")
    return [cls(trust.get(name), **params.get(name, {})) for name, cls in registered_cues().items()]


def _load_builtin() -> None:
    # The built-in cue modules register on import (imported here to avoid import cycles).
    from reasonnav.vlm.cues import (  # noqa: F401
        department,
        directory,
        floor,
        gradient,
        note,
        series,
        sign,
        visited,
    )


# ----------------------------------------------------------------------------------------------
# Helpers shared by cue models
# ----------------------------------------------------------------------------------------------


def door_label(lm: Landmark) -> RoomLabel | None:
    """A door landmark's read label, parsed (None when unread or unreadable)."""
    label = lm.info.get("label")
    if label in (None, "", -1, -2, "-1", "-2"):
        return None
    return parse_label(str(label))


def read_doors(lms: list[Landmark], series: tuple[str, str] | None = None) -> list[tuple[Landmark, RoomLabel]]:
    """Visited doors with a readable label (of ``series`` unless it is None), with their labels."""
    out = []
    for lm in lms:
        n = door_label(lm) if lm.category == DOOR and lm.visited else None
        if n is not None and (series is None or n.series == series):
            out.append((lm, n))
    return out


def bearing(a: tuple[float, float], b: tuple[float, float]) -> float:
    """Map-frame yaw from ``a`` to ``b``, radians."""
    return math.atan2(b[1] - a[1], b[0] - a[0])


def in_cone(
    origin: tuple[float, float], yaw: float, xy: tuple[float, float], half_angle: float, min_dist: float = 0.3
) -> bool:
    """Whether ``xy`` lies in the cone of ``half_angle`` round ``yaw`` from ``origin``."""
    if math.hypot(xy[0] - origin[0], xy[1] - origin[1]) < min_dist:
        return False
    return abs(wrap_angle(bearing(origin, xy) - yaw)) <= half_angle


def cone_field(origin: tuple[float, float], yaw: float, half_angle: float, min_dist: float = 1.0) -> Field:
    """+1 inside the cone (beyond ``min_dist``), -1 outside, smooth over 15 degrees at its edge."""

    def f(xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        dx, dy = xs - origin[0], ys - origin[1]
        off = np.abs(np.angle(np.exp(1j * (np.arctan2(dy, dx) - yaw))))
        out = np.tanh((half_angle - off) / math.radians(15.0))
        return np.where(np.hypot(dx, dy) < min_dist, 0.0, out)

    return f


def gaussian_field(xy: tuple[float, float], sigma: float) -> Field:
    """A bump at ``xy``: 0 far away, +2 at the point (log-likelihood), width ``sigma`` metres."""

    def f(xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        d2 = (xs - xy[0]) ** 2 + (ys - xy[1]) ** 2
        return 2.0 * np.exp(-0.5 * d2 / (sigma * sigma))

    return f


def dip_field(points: list[tuple[float, float]], radius: float, depth: float = 2.0) -> Field:
    """-``depth`` within ``radius`` metres of any of ``points`` (fading out to twice the radius)."""
    pts = np.asarray(points, float).reshape(-1, 2)

    def f(xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        if pts.size == 0:
            return np.zeros_like(xs, dtype=float)
        d = np.full(xs.shape, np.inf)
        for px, py in pts:
            d = np.minimum(d, np.hypot(xs - px, ys - py))
        return -depth * np.clip(2.0 - d / radius, 0.0, 1.0)

    return f
