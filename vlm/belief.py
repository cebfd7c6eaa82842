"""The goal-likelihood map: one belief over where the goal is, to which every cue model adds evidence.

The symbolic counterpart of VLFM's value map. A coarse grid (``cell`` metres, default 1 m) covers
the robot's own occupancy map (or, without one, the landmarks) with a margin for what lies beyond
its frontiers. It holds a log-likelihood per cell, starting flat; each piece of
:class:`reasonnav.vlm.cues.Evidence` with a ``field`` adds ``trust * field`` to it. How far each
piece moved the belief (total variation between the normalised map before and after) is kept, so
a decision can say which cues moved it, and :meth:`BeliefMap.flatness` says when nothing has (the
decision then prefers the landmark whose reading would narrow the belief most).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from reasonnav.perception.landmarks import Landmark
    from reasonnav.types import OccupancyGrid, Pose2D
    from reasonnav.vlm.cues import Evidence

#: Above this flatness (1 - total variation from uniform) the belief is taken as flat: "nothing known".
FLAT = 0.9


@dataclass
class Contribution:
    """One piece of evidence added to the belief.

    Attributes:
        cue: the cue model's name.
        kind: the evidence's kind.
        trust: its weight.
        text: its reasoning clause.
        moved: total variation distance (0-1) between the belief before and after it.
    """

    cue: str
    kind: str
    trust: float
    text: str
    moved: float


class BeliefMap:
    """A goal-likelihood grid over the map frame.

    Args:
        bounds: (x_min, y_min, x_max, y_max) in metres, map frame.
        cell: cell side in metres (grown so the grid stays under ``max_cells`` cells).
        max_cells: the most cells the grid may have.
    """

    def __init__(self, bounds: tuple[float, float, float, float], cell: float = 1.0, max_cells: int = 12000) -> None:
        x0, y0, x1, y1 = (float(v) for v in bounds)
        if not (x1 > x0 and y1 > y0) or cell <= 0:
            raise ValueError(f"BeliefMap: empty bounds {bounds!r} or cell {cell!r}")
        w, h = x1 - x0, y1 - y0
        cell = max(float(cell), math.sqrt(w * h / max_cells))
        nx, ny = max(1, int(math.ceil(w / cell))), max(1, int(math.ceil(h / cell)))
        self.cell = cell
        self.origin = (x0, y0)
        self.shape = (ny, nx)
        xs = x0 + (np.arange(nx) + 0.5) * cell
        ys = y0 + (np.arange(ny) + 0.5) * cell
        self.xs, self.ys = np.meshgrid(xs, ys)
        self.log = np.zeros(self.shape)
        self.contributions: list[Contribution] = []

    @classmethod
    def for_snapshot(
        cls,
        lms: list[Landmark],
        robot: Pose2D,
        grid: OccupancyGrid | None = None,
        margin: float = 10.0,
        cell: float = 1.0,
    ) -> BeliefMap:
        """A flat belief over the robot's map (or the landmarks and the robot) plus ``margin`` metres."""
        pts = [(robot.x, robot.y)] + [lm.xy for lm in lms]
        if grid is not None:
            gx0, gy0 = grid.origin
            gh, gw = grid.shape
            pts += [(gx0, gy0), (gx0 + gw * grid.resolution, gy0 + gh * grid.resolution)]
        arr = np.asarray(pts, float)
        lo, hi = arr.min(axis=0) - margin, arr.max(axis=0) + margin
        return cls((lo[0], lo[1], hi[0], hi[1]), cell=cell)

    # -- evidence ----------------------------------------------------------------------------
    def add(self, evidence: Evidence) -> float:
        """Add ``trust * field`` of one piece of evidence; returns how far it moved the belief (0-1)."""
        if evidence.field is None or evidence.trust == 0:
            return 0.0
        before = self.probability()
        values = np.asarray(evidence.field(self.xs, self.ys), float)
        if values.shape != self.shape or not np.all(np.isfinite(values)):
            raise ValueError(f"cue {evidence.cue!r}: its field must be finite and of the grid's shape")
        self.log = self.log + evidence.trust * values
        moved = 0.5 * float(np.abs(self.probability() - before).sum())
        self.contributions.append(Contribution(evidence.cue, evidence.kind, evidence.trust, evidence.text, moved))
        return moved

    def moved_by(self, min_moved: float = 0.02) -> list[Contribution]:
        """The contributions that moved the belief by at least ``min_moved``, largest first."""
        return sorted((c for c in self.contributions if c.moved >= min_moved), key=lambda c: -c.moved)

    # -- reading -----------------------------------------------------------------------------
    def probability(self) -> np.ndarray:
        """The normalised belief (sums to 1)."""
        p = np.exp(self.log - self.log.max())
        return p / p.sum()

    def flatness(self) -> float:
        """1 minus the total variation distance from a flat belief: 1 when flat, towards 0 as it concentrates."""
        p = self.probability()
        return 1.0 - 0.5 * float(np.abs(p - 1.0 / p.size).sum())

    def is_flat(self, threshold: float = FLAT) -> bool:
        """Whether nothing has narrowed the belief much (see :data:`FLAT`)."""
        return self.flatness() >= threshold

    def mass_near(self, xy: tuple[float, float], radius: float) -> float:
        """Probability that the goal lies within ``radius`` metres of ``xy``."""
        d2 = (self.xs - xy[0]) ** 2 + (self.ys - xy[1]) ** 2
        return float(self.probability()[d2 <= radius * radius].sum())

    def expected_distance(self, xy: tuple[float, float]) -> float:
        """Expected straight-line distance (metres) from ``xy`` to the goal under the belief."""
        d = np.hypot(self.xs - xy[0], self.ys - xy[1])
        return float((self.probability() * d).sum())

    def peak(self) -> tuple[float, float]:
        """The most likely cell's centre (x, y), metres."""
        r, c = np.unravel_index(int(np.argmax(self.log)), self.shape)
        return float(self.xs[r, c]), float(self.ys[r, c])

    def value_at(self, xy: tuple[float, float]) -> float:
        """The belief's probability of the cell holding ``xy`` (0 outside the grid)."""
        c = int(math.floor((xy[0] - self.origin[0]) / self.cell))
        r = int(math.floor((xy[1] - self.origin[1]) / self.cell))
        if not (0 <= r < self.shape[0] and 0 <= c < self.shape[1]):
            return 0.0
        return float(self.probability()[r, c])

    # -- drawing -----------------------------------------------------------------------------
    def draw(self, image: np.ndarray, to_px, alpha: float = 0.45) -> np.ndarray:
        """The belief tinted over a map picture (a copy): cells above the flat level in orange.

        Args:
            image: HxWx3 uint8 RGB picture of the map.
            to_px: map point (x, y) -> pixel (u, v) of that picture (an affine map, e.g. North up).
            alpha: the strongest tint's opacity.
        """
        out = image.copy()
        h, w = out.shape[:2]
        p = self.probability()
        ratio = p * p.size  # 1 = the flat level
        strength = np.clip(np.log(np.maximum(ratio, 1e-12)) / 2.0, 0.0, 1.0)
        if not strength.any():
            return out
        # Invert the affine map (three points give it) to find every pixel's cell.
        o = np.array(to_px((0.0, 0.0)), float)
        ex = np.array(to_px((1.0, 0.0)), float) - o
        ey = np.array(to_px((0.0, 1.0)), float) - o
        inv = np.linalg.inv(np.column_stack([ex, ey]))
        if abs(inv[0, 1]) <= 1e-12 * abs(inv[0, 0]) and abs(inv[1, 0]) <= 1e-12 * abs(inv[1, 1]):
            # Axis-aligned (North up, the decision pictures): a column's cell depends only on u and a
            # row's only on v, so two 1-D lookups give the same cells as the per-pixel product below.
            c = np.floor((inv[0, 0] * (np.arange(w) + 0.5 - o[0]) - self.origin[0]) / self.cell).astype(int)
            r = np.floor((inv[1, 1] * (np.arange(h) + 0.5 - o[1]) - self.origin[1]) / self.cell).astype(int)
            cok = (c >= 0) & (c < self.shape[1])
            rok = (r >= 0) & (r < self.shape[0])
            a = np.zeros((h, w), np.float32)
            a[np.ix_(rok, cok)] = alpha * strength[np.ix_(r[rok], c[cok])]
        else:
            vv, uu = np.mgrid[0:h, 0:w]
            uv = np.stack([uu.ravel() + 0.5 - o[0], vv.ravel() + 0.5 - o[1]])
            x, y = inv @ uv
            c = np.floor((x - self.origin[0]) / self.cell).astype(int)
            r = np.floor((y - self.origin[1]) / self.cell).astype(int)
            ok = (r >= 0) & (r < self.shape[0]) & (c >= 0) & (c < self.shape[1])
            a = np.zeros(h * w)
            a[ok] = alpha * strength[r[ok], c[ok]]
            a = a.reshape(h, w)
        # Blend only the tinted pixels (an untinted one is unchanged: a = 0 leaves it as it is), in
        # float32 and in place: a 768 px picture's float64 temporaries were ~50 MB of an episode's peak.
        sel = a > 0
        av = a[sel].astype(np.float32)[:, None]
        px = out[sel].astype(np.float32)
        px *= 1.0 - av
        px += np.array([255.0, 120.0, 0.0], np.float32) * av
        out[sel] = px.astype(np.uint8)
        return out

def draw_on_decision_map(
    image: np.ndarray, belief: BeliefMap, grid: OccupancyGrid, snapshot, trajectory=None
) -> np.ndarray:
    """The belief tinted over a decision picture drawn by ``render_decision_map`` (North up).

    Args:
        image: the decision picture (HxWx3 uint8 RGB, square).
        belief: the decision's belief.
        grid: the occupancy map the picture was drawn from.
        snapshot: the snapshot it was drawn from.
        trajectory: the trajectory it was drawn with (these three fix its scale and offset).
    """
    from reasonnav.perception.map_image import image_mapper

    return belief.draw(image, image_mapper(grid, snapshot, size=int(image.shape[0]), trajectory=trajectory))
