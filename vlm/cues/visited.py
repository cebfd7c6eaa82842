"""Already-looked-here cue: where the robot has read doors or mapped free space, the goal is less likely.

A read door that is not the goal rules out its own spot; space the robot's map shows free was
looked at (the goal's plate would have been seen from near it), so the belief moves to what is
still unknown. :func:`checked` says whether a predicted spot has been looked at, and
:func:`seen_again` names unread door landmarks that are a read door seen again from another angle.
"""

from __future__ import annotations

import math

import numpy as np

from reasonnav.labels import same_label
from reasonnav.perception.landmarks import DOOR, Landmark
from reasonnav.types import OccupancyGrid, Pose2D
from reasonnav.vlm.cues import Cue, CueContext, Evidence, dip_field, read_doors, register_cue


def checked(spot: tuple[float, float], robot: Pose2D, grid: OccupancyGrid | None, spot_radius: float) -> bool:
    """Whether a predicted spot has been looked at: the robot is near it or the map knows it.

    A predicted door spot lies on a wall line, whose cells behind the face stay unknown: the
    corridor in front of it (free cells within 1.5 m) is what the robot has looked at.
    """
    if robot.distance_to(spot) <= spot_radius:
        return True
    if grid is None:
        return False
    r0, c0 = grid.world_to_cell(*spot)
    n = int(math.ceil(1.5 / grid.resolution))
    rows, cols = grid.shape
    ra, rb, ca, cb = max(0, r0 - n), min(rows, r0 + n + 1), max(0, c0 - n), min(cols, c0 + n + 1)
    if ra >= rb or ca >= cb:
        return False
    return bool(grid.free_mask()[ra:rb, ca:cb].any())


def seen_again(lms: list[Landmark], unvisited: list[int], same_door: float) -> list[int]:
    """Unvisited door landmarks within ``same_door`` metres of a read door (the same door again)."""
    read = [lm.xy for lm, _ in read_doors(lms)]
    return [
        i for i in unvisited
        if lms[i].category == DOOR and any(math.dist(lms[i].xy, xy) <= same_door for xy in read)
    ]


def _free_field(grid: OccupancyGrid, depth: float):
    free = grid.free_mask()

    def f(xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        res = grid.resolution
        c = np.floor((xs - grid.origin[0]) / res).astype(int)
        r = np.floor((ys - grid.origin[1]) / res).astype(int)
        ok = (r >= 0) & (r < free.shape[0]) & (c >= 0) & (c < free.shape[1])
        out = np.zeros(xs.shape, float)
        out[ok] = np.where(free[r[ok], c[ok]], -depth, 0.0)
        return out

    return f


@register_cue
class VisitedCue(Cue):
    """Dips round read doors that are not the goal and over mapped free space (kind ``visited``)."""

    name = "visited"
    default_trust = 0.6

    def observe(self, ctx: CueContext) -> list[Evidence]:
        """One ``visited`` evidence, or nothing before anything was read or mapped."""
        doors = [lm.xy for lm, _ in read_doors(ctx.lms) if not same_label(str(lm.info.get("label")), ctx.target)]
        if not doors and ctx.grid is None:
            return []
        dips = dip_field(doors, 1.0)
        free = _free_field(ctx.grid, 0.5) if ctx.grid is not None else None

        def field(xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
            out = dips(xs, ys)
            return out + free(xs, ys) if free is not None else out

        text = f"{len(doors)} read door(s) are not {ctx.name}" + ("; mapped free space was looked at" if free else "")
        return [self.evidence("visited", text, field=field, data={"read_doors": len(doors)})]
