"""View-frustum culling for pybullet's tiny renderer, exact by construction.

The tiny renderer transforms and clips every triangle of every visible body it holds, in view or
not: in the hospital the eleven people (spheres and capsules) cost about 1.5 ms of a 6.5 ms
160x120 frame although most are behind the camera or on another floor. It skips bodies whose colour
has alpha 0, so before a frame :class:`ViewCuller` gives alpha 0 to the bodies whose bounding sphere
lies entirely outside the camera's frustum and restores the colours of those that came back into
it. A body left out cannot cover a pixel, so frames are the same (tests compare them pixel for
pixel); only bodies whose visibility changed cost a ``changeVisualShape`` call.

Colours are read once from the client (``getVisualShapeData``) at a body's first hiding: the
client's own record of an array's colours is not reliable after ``changeVisualShape``, the
renderer's is, and every shape is restored by index. Nothing else may change a registered body's
colour while it is registered.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p

#: Metres added to every bounding radius, and the share of the distance in front of the camera (the
#: renderer samples pixels half a pixel off their centres: about 0.3 % of the distance at 160x120).
MARGIN = 0.05
MARGIN_PER_M = 0.02


@dataclass
class CullStats:
    """Counters: frames culled, hide and restore calls, bodies hidden at the last frame."""

    frames: int = 0
    hides: int = 0
    restores: int = 0
    hidden: int = 0


class ViewCuller:
    """Hides the registered bodies of one pybullet client that a camera cannot see (see the module docstring).

    Args:
        client: the pybullet client that renders.
    """

    def __init__(self, client: int) -> None:
        self.client = client
        self._ids: list[int] = []
        self._index: dict[int, int] = {}
        self._pos = np.zeros((64, 3))
        self._rad = np.zeros(64)
        self._hidden = np.zeros(64, dtype=bool)
        self._live = np.zeros(64, dtype=bool)
        self._colours: dict[int, list[tuple[float, float, float, float]]] = {}
        self.stats = CullStats()

    def register(self, body: int, pos: tuple[float, ...], radius: float) -> None:
        """A body that may be hidden when out of view; ``radius`` bounds its shapes about its origin."""
        if not math.isfinite(radius) or body in self._index:
            return
        i = len(self._ids)
        if i >= len(self._pos):
            self._pos = np.concatenate([self._pos, np.zeros_like(self._pos)])
            self._rad = np.concatenate([self._rad, np.zeros_like(self._rad)])
            self._hidden = np.concatenate([self._hidden, np.zeros_like(self._hidden)])
            self._live = np.concatenate([self._live, np.zeros_like(self._live)])
        self._index[body] = i
        self._ids.append(body)
        self._pos[i] = pos[:3]
        self._rad[i] = radius
        self._live[i] = True

    def forget(self, body: int) -> None:
        """The body was removed from the client."""
        i = self._index.pop(body, None)
        if i is not None:
            self._live[i] = False
            self._hidden[i] = False
            self._colours.pop(body, None)

    def moved(self, body: int, pos: tuple[float, ...]) -> None:
        """The body's base is now at ``pos``."""
        i = self._index.get(body)
        if i is not None:
            self._pos[i] = pos[:3]

    def restore_all(self) -> None:
        """Show every hidden body again (e.g. before a renderer that does not go through :meth:`apply`)."""
        for i in np.flatnonzero(self._hidden[: len(self._ids)]):
            self._show(int(i))

    def apply(self, world_T_cam: np.ndarray, hfov: float, vfov: float, near: float, far: float) -> None:
        """Hide the bodies outside this camera's frustum and show those inside it.

        Args:
            world_T_cam: 4x4 optical camera pose (x right, y down, z forward).
            hfov: horizontal field of view, radians.
            vfov: vertical field of view, radians.
            near: near plane, metres.
            far: far plane, metres.
        """
        n = len(self._ids)
        if n == 0:
            return
        d = self._pos[:n] - world_T_cam[:3, 3]
        cam = d @ world_T_cam[:3, :3]  # (x right, y down, z forward) per body
        x, y, z = cam[:, 0], cam[:, 1], cam[:, 2]
        r = self._rad[:n] + MARGIN + MARGIN_PER_M * np.maximum(z, 0.0)
        ch, sh = math.cos(hfov / 2.0), math.sin(hfov / 2.0)
        cv, sv = math.cos(vfov / 2.0), math.sin(vfov / 2.0)
        visible = ((z > near - r) & (z < far + r)
                   & (np.abs(x) * ch - z * sh < r) & (np.abs(y) * cv - z * sv < r))
        live = self._live[:n]
        hidden = self._hidden[:n]
        for i in np.flatnonzero(live & ~visible & ~hidden):
            self._hide(int(i))
        for i in np.flatnonzero(live & visible & hidden):
            self._show(int(i))
        self.stats.frames += 1
        self.stats.hidden = int(self._hidden[:n].sum())

    # -- internals ---------------------------------------------------------------------------
    def _hide(self, i: int) -> None:
        body = self._ids[i]
        if body not in self._colours:
            self._colours[body] = [tuple(row[7]) for row in p.getVisualShapeData(body, physicsClientId=self.client)]
        p.changeVisualShape(body, -1, rgbaColor=[1.0, 1.0, 1.0, 0.0], physicsClientId=self.client)
        self._hidden[i] = True
        self.stats.hides += 1

    def _show(self, i: int) -> None:
        body = self._ids[i]
        for k, rgba in enumerate(self._colours.get(body, [])):
            p.changeVisualShape(body, -1, shapeIndex=k, rgbaColor=list(rgba), physicsClientId=self.client)
        self._hidden[i] = False
        self.stats.restores += 1


__all__ = ["ViewCuller", "CullStats", "MARGIN", "MARGIN_PER_M"]
