"""Numbering-along-a-wall cue: read door numbers on one wall give a gradient per metre.

The paper's prompt: "following ascending/descending door number patterns ... skip doors". Two
read doors of the goal's series on the same wall give a gradient (numbers per metre); the spot
where the goal should be is extrapolated (kind ``spot``, at most ``max_extrapolation`` metres), and
the way along the wall that the numbers move towards the goal's is a direction to follow (kind
``numbering``) however far it is. Doors with the goal's parity are paired first (odd and even
numbers are often on opposite sides of a corridor); doors facing each other across a corridor
are never paired (their "gradient" points across it). A spot beyond the end of the corridor the
doors face (a wall the robot's map shows across it before the spot, :func:`corridor_ends_before`)
is not given: the run of numbers cannot go on along that wall there (it turns back along the
other side, as in a U, or round a corner).
"""

from __future__ import annotations

import math

import numpy as np

from reasonnav.labels import RoomLabel
from reasonnav.perception.landmarks import Landmark
from reasonnav.types import OccupancyGrid, Pose2D, wrap_angle
from reasonnav.vlm.cues import (
    Cue,
    CueContext,
    Evidence,
    Heading,
    bearing,
    gaussian_field,
    read_doors,
    register_cue,
)


def same_wall(a: Landmark, b: Landmark, max_offset: float = 1.0) -> bool:
    """Whether two doors sit on the same wall: parallel normals and side by side along the wall.

    Doors facing each other across a corridor (odd / even sides) carry interleaved numbers, and a
    "gradient" between them points across the corridor, not along it.
    """
    if a.normal is None or b.normal is None:
        return True
    if abs(wrap_angle(a.normal - b.normal)) > math.radians(30.0):
        return False
    dx, dy = b.xy[0] - a.xy[0], b.xy[1] - a.xy[1]
    return abs(dx * math.cos(a.normal) + dy * math.sin(a.normal)) <= max_offset


def corridor_ends_before(grid: OccupancyGrid | None, door: Landmark, spot: tuple[float, float],
                         offset: float = 1.2, half_width: float = 0.8) -> bool:
    """Whether the robot's map shows the corridor in front of ``door`` ending before ``spot``.

    Walks the line parallel to door -> spot, ``offset`` metres into the corridor in front of the
    door (along its normal), in steps of half a cell, looking at the cells within ``half_width``
    either side of it. While any of them is mapped free the corridor goes on; the first step with
    none free decides: a mapped wall there or half a cell before (occupied cells) is the
    corridor's end, nothing but unknown space means the map does not know yet. A person in the
    corridor leaves free cells beside them, so only a wall across it ends it. Without a map or a
    door normal the answer is False.
    """
    if grid is None or door.normal is None:
        return False
    dx, dy = spot[0] - door.xy[0], spot[1] - door.xy[1]
    length = math.hypot(dx, dy)
    if length < 2.0:
        return False
    ux, uy = dx / length, dy / length
    px, py = -uy, ux  # across the corridor
    ox = door.xy[0] + math.cos(door.normal) * offset
    oy = door.xy[1] + math.sin(door.normal) * offset
    res = grid.resolution
    ts = np.arange(1.0, length, res / 2.0)[:, None]  # the first metre is the door's recess
    lat = np.arange(-half_width, half_width + 1e-9, res)[None, :]
    c = np.floor((ox + ux * ts + px * lat - grid.origin[0]) / res).astype(int)
    r = np.floor((oy + uy * ts + py * lat - grid.origin[1]) / res).astype(int)
    rows, cols = grid.data.shape
    inside = (r >= 0) & (r < rows) & (c >= 0) & (c < cols)
    v = np.full(r.shape, -1, dtype=int)
    v[inside] = grid.data[r[inside], c[inside]]
    free = ((v >= 0) & (v < grid.FREE_THRESHOLD)).any(axis=1)
    if free.all():
        return False
    k = int(np.argmin(free))  # the first step with no free cell across the band
    occupied = (v[max(k - 1, 0): k + 1] >= grid.OCCUPIED_THRESHOLD).any()
    return bool(occupied)


@register_cue
class GradientCue(Cue):
    """Door numbers along a wall: a predicted goal spot and the way the numbers rise to the goal.

    Args:
        trust: weight (0-1).
        min_gradient: numbers per metre below which two doors give no usable pattern.
        max_gradient: numbers per metre above which two doors are not one run of numbers.
        max_extrapolation: metres; a spot predicted farther along a wall is not given.
        recalibrate: metres; doors farther than twice this from the robot give no direction.
        sigma: metres; width of the predicted spot in the belief.
    """

    name = "gradient"
    default_trust = 0.7

    def __init__(
        self,
        trust: float | None = None,
        min_gradient: float = 0.05,
        max_gradient: float = 1.5,
        max_extrapolation: float = 40.0,
        recalibrate: float = 12.0,
        sigma: float = 4.0,
    ) -> None:
        super().__init__(trust)
        self.min_gradient = min_gradient
        self.max_gradient = max_gradient
        self.max_extrapolation = max_extrapolation
        self.recalibrate = recalibrate
        self.sigma = sigma

    def observe(self, ctx: CueContext) -> list[Evidence]:
        """``spot`` evidence (best first) and at most one ``numbering`` heading."""
        if ctx.goal is None:
            return []
        out = []
        for (px, py), (a, b), grad, normal in self.spots(ctx.goal, ctx.lms, ctx.robot, grid=ctx.grid):
            out.append(
                self.evidence(
                    "spot",
                    f"doors {a} and {b} change by {abs(grad):.1f} per metre, so {ctx.name} should be near "
                    f"({px:.1f}, {py:.1f})",
                    field=gaussian_field((px, py), self.sigma),
                    spot=(px, py),
                    data={"doors": (a, b), "gradient": grad, "normal": normal},
                )
            )
        heading = self.heading(ctx.goal, ctx.lms, ctx.robot)
        if heading is not None:
            out.append(
                self.evidence(
                    "numbering",
                    f"the door numbers rise towards {ctx.name} along {heading.what}",
                    heading=heading,
                    field=_ahead_field(heading),
                )
            )
        return out

    def wall_pair(
        self, anchor: Landmark, an: RoomLabel, group: list[tuple[Landmark, RoomLabel]]
    ) -> tuple[Landmark, RoomLabel, float] | None:
        """The anchor's partner and their gradient (numbers per metre from anchor to partner).

        The partner is the nearest other number of ``group`` on the anchor's wall, 1-25 m away;
        None without one, or when the slope is implausible (doors 3-6 m apart differ by 1-2: a
        "gradient" far off that is two zones, not a pattern).
        """
        partners = [
            d for d in group
            if d[1].number != an.number and 1.0 <= math.dist(d[0].xy, anchor.xy) <= 25.0 and same_wall(anchor, d[0])
        ]
        if not partners:
            return None
        partner, pn = min(partners, key=lambda d: math.dist(d[0].xy, anchor.xy))
        grad = (pn.number - an.number) / math.dist(partner.xy, anchor.xy)
        if not self.min_gradient <= abs(grad) <= self.max_gradient:
            return None
        return partner, pn, grad

    def spots(
        self, goal: RoomLabel, lms: list[Landmark], robot: Pose2D, max_anchors: int = 3,
        grid: OccupancyGrid | None = None,
    ) -> list[tuple[tuple[float, float], tuple[str, str], float, float | None]]:
        """Predicted goal spots from pairs of read doors near the robot, best first.

        An anchor is a numbered door near the robot (nearest first), paired by :meth:`wall_pair`.
        A pair that puts the goal more than ``max_extrapolation`` metres away gives no spot, nor one
        beyond the end of the anchor's corridor on ``grid`` (:func:`corridor_ends_before`).

        Returns:
            (spot, (anchor's label, partner's label), numbers per metre, the anchor's normal): the
            spot lies on the anchor's wall, facing the same way.
        """
        doors = read_doors(lms, goal.series)
        spots: list[tuple[tuple[float, float], tuple[str, str], float, float | None]] = []
        seen: set[tuple[str, str]] = set()
        same_parity = [d for d in doors if d[1].number % 2 == goal.number % 2]
        for group in (same_parity, doors):
            if len(group) < 2:
                continue
            for anchor, an in sorted(group, key=lambda d: robot.distance_to(d[0].xy))[:max_anchors]:
                pair = self.wall_pair(anchor, an, group)
                if pair is None:
                    continue
                partner, pn, grad = pair
                key = tuple(sorted((anchor.id, partner.id)))
                if key in seen:
                    continue
                seen.add(key)
                sep = math.dist(partner.xy, anchor.xy)
                ux, uy = (partner.xy[0] - anchor.xy[0]) / sep, (partner.xy[1] - anchor.xy[1]) / sep
                along = (goal.number - an.number) / grad
                if abs(along) > self.max_extrapolation:
                    continue  # the goal is not along this corridor's numbering
                spot = (anchor.xy[0] + ux * along, anchor.xy[1] + uy * along)
                if corridor_ends_before(grid, anchor, spot):
                    continue  # a wall first: the numbers turn back along the other side or round a corner
                spots.append((spot, (str(an), str(pn)), grad, anchor.normal))
        return spots

    def heading(self, goal: RoomLabel, lms: list[Landmark], robot: Pose2D) -> Heading | None:
        """The way along a wall that read door numbers move towards the goal's, or None.

        Taken from the nearest same-wall pair (:meth:`wall_pair`) of read doors near the robot.
        """
        doors = [d for d in read_doors(lms, goal.series) if robot.distance_to(d[0].xy) <= 2 * self.recalibrate]
        for anchor, an in sorted(doors, key=lambda d: robot.distance_to(d[0].xy)):
            pair = self.wall_pair(anchor, an, doors)
            if pair is None:
                continue
            partner, pn, grad = pair
            yaw = bearing(anchor.xy, partner.xy)
            if (goal.number - an.number) / grad < 0:
                yaw = wrap_angle(yaw + math.pi)
            return Heading(anchor.xy, yaw, "numbering", None, f"the wall from door {an} past door {pn}")
        return None


def _ahead_field(heading: Heading, band: float = 6.0):
    """+1 ahead of the origin within ``band`` metres of the line, -1 behind it."""
    c, s = math.cos(heading.yaw), math.sin(heading.yaw)

    def f(xs, ys):
        dx, dy = xs - heading.origin[0], ys - heading.origin[1]
        along = dx * c + dy * s
        off = np.abs(-dx * s + dy * c)
        return np.tanh(along / 3.0) * np.clip(1.5 - off / band, 0.0, 1.0)

    return f
