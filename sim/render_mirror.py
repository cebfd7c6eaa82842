"""A render-only copy of the world that holds just the bodies a camera could see.

pybullet's TinyRenderer pays for every body its client holds, in view or not: in an 800-room
building (1,643 bodies) a 160x120 frame cost 24.6 ms against 11.1 ms with only the 45 bodies
within the far plane, and the pixels were the same. :class:`RenderMirror` keeps a second
``DIRECT`` client for rendering: before each frame it adds the bodies whose bounding sphere comes
within the far plane of the camera (plus a margin) and removes those that went well beyond it.
Collision, lidar and everything else stay in the world's own client, with every body.

The mirror is exact by construction: a body left out lies entirely beyond the far plane, where
nothing is drawn. Body poses follow the world's moves (:meth:`moved`); tracked bodies (the robot)
are read from the world's client before each frame. Segmentation ids are mapped back to the world
client's body ids, so the detector's registry keeps working. Coplanar surfaces drawn in a
different order could in principle resolve a depth tie the other way; the world mounts plates a
few millimetres proud of walls and doors, and the test compares frames pixel for pixel.

Shapes are re-created from the same arguments the world used (:class:`ShapeRecipe`), textures from
the same files.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p

from reasonnav.sim.view_cull import ViewCuller

#: Metres beyond the far plane within which a body is added (hysteresis: removed beyond 3x this).
MARGIN = 4.0


@dataclass
class ShapeRecipe:
    """How a visual shape was made: ``createVisualShape`` or ``createVisualShapeArray`` arguments."""

    array: bool
    kwargs: dict[str, Any]
    radius: float = 0.0  # bounding radius about the body origin, metres


@dataclass
class _Body:
    shape: int  # the world client's visual shape id
    texture: int | None = None  # the world client's texture id
    radius: float = 0.0
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    orn: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    tracked: bool = False
    mirror: int | None = None  # body id in the render client, when present


@dataclass
class MirrorStats:
    """Counters: frames rendered, bodies added and removed, bodies held at the last frame."""

    frames: int = 0
    added: int = 0
    removed: int = 0
    held: int = 0


def _mesh_radius(path: str, scale: Any = None) -> float:
    """Largest distance of an OBJ file's vertices from its origin (with an optional mesh scale)."""
    s = np.ones(3) if scale is None else np.abs(np.asarray(scale, dtype=float).reshape(-1)[:3])
    with open(path, encoding="utf-8") as f:
        rows = [line.split()[1:4] for line in f if line.startswith("v ")]
    if not rows:
        return 0.0
    v = np.asarray(rows, dtype=float) * s
    return float(np.sqrt((v * v).sum(axis=1)).max())


def _shape_radius(shape_type: int, kw: dict[str, Any], index: int | None = None) -> float:
    """Bounding radius of one shape about the body origin (frame offset included)."""

    def arg(name: str, default: Any) -> Any:
        v = kw.get(name, default)
        return v[index] if index is not None and isinstance(v, list | tuple) and v is not default else v

    frame = np.asarray(arg("visualFramePositions" if index is not None else "visualFramePosition",
                           [0.0, 0.0, 0.0]) or [0.0, 0.0, 0.0], dtype=float)
    off = float(np.linalg.norm(frame))
    if shape_type == p.GEOM_BOX:
        return off + float(np.linalg.norm(np.asarray(arg("halfExtents", [0.0, 0.0, 0.0]), dtype=float)))
    if shape_type == p.GEOM_SPHERE:
        return off + float(arg("radius" if index is None else "radii", 0.5))
    if shape_type in (p.GEOM_CYLINDER, p.GEOM_CAPSULE):
        r = float(arg("radius" if index is None else "radii", 0.5))
        half = float(arg("length" if index is None else "lengths", 1.0)) / 2.0
        return off + math.hypot(r, half) + (r if shape_type == p.GEOM_CAPSULE else 0.0)
    if shape_type == p.GEOM_MESH:
        name = arg("fileName" if index is None else "fileNames", None)
        if name and Path(str(name)).suffix.lower() == ".obj":
            return off + _mesh_radius(str(name), arg("meshScale" if index is None else "meshScales", None))
    return math.inf  # unknown extent: always rendered


def recipe_radius(array: bool, kwargs: dict[str, Any], shape_type: int | None = None) -> float:
    """Bounding radius of a visual shape made with these arguments (inf when it cannot be bounded)."""
    if not array:
        return _shape_radius(int(shape_type if shape_type is not None else kwargs["shapeType"]), kwargs)
    types = kwargs["shapeTypes"]
    return max((_shape_radius(int(t), kwargs, i) for i, t in enumerate(types)), default=0.0)


class RenderMirror:
    """The render-only client (see the module docstring).

    Args:
        source: the world's pybullet client.
        far: the cameras' far plane, metres (bodies whose bounding sphere lies beyond it are left out).
    """

    def __init__(self, source: int, far: float = 40.0) -> None:
        self.source = source
        self.far = float(far)
        self.client = -1  # connected at the first frame
        self.shapes: dict[int, ShapeRecipe] = {}
        self.texture_files: dict[int, str] = {}
        self.bodies: dict[int, _Body] = {}
        self._shape_map: dict[int, int] = {}
        self._texture_map: dict[int, int] = {}
        self._lut = np.full(1, -1, dtype=np.int32)  # render body id -> world body id
        # Per registered body, in registration order: world id, base position, bounding radius, held.
        self._ids: list[int] = []
        self._index: dict[int, int] = {}
        self._pos = np.zeros((64, 3))
        self._rad = np.zeros(64)
        self._held = np.zeros(64, dtype=bool)
        self._tracked: list[int] = []
        self.stats = MirrorStats()
        #: Hide the held bodies outside the camera's view too (:class:`ViewCuller`, made on connecting).
        self.view_cull = False
        self.culler: ViewCuller | None = None

    # -- what the world tells it ---------------------------------------------------------------
    def shape(self, shape_id: int, recipe: ShapeRecipe) -> None:
        """Remember how a world visual shape was made."""
        self.shapes[shape_id] = recipe

    def texture(self, texture_id: int, path: str) -> None:
        """Remember the file a world texture was loaded from."""
        self.texture_files[texture_id] = path

    def body(self, body: int, shape: int, tracked: bool = False) -> None:
        """A world body drawn with ``shape``; ``tracked`` bodies are moved without :meth:`moved` (the robot)."""
        recipe = self.shapes.get(shape)
        radius = recipe.radius if recipe is not None else math.inf
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.source)
        self.bodies[body] = _Body(shape, None, radius, tuple(pos), tuple(orn), tracked)
        i = len(self._ids)
        if i >= len(self._pos):
            self._pos = np.concatenate([self._pos, np.zeros_like(self._pos)])
            self._rad = np.concatenate([self._rad, np.zeros_like(self._rad)])
            self._held = np.concatenate([self._held, np.zeros_like(self._held)])
        self._index[body] = i
        self._ids.append(body)
        self._pos[i] = pos
        self._rad[i] = radius
        if tracked:
            self._tracked.append(body)

    def set_texture(self, body: int, texture_id: int) -> None:
        """The body's visual shape is drawn with this world texture."""
        b = self.bodies[body]
        b.texture = texture_id
        if b.mirror is not None:
            p.changeVisualShape(b.mirror, -1, textureUniqueId=self._mirror_texture(texture_id),
                                rgbaColor=[1, 1, 1, 1], physicsClientId=self.client)

    def moved(self, body: int, pos: tuple[float, ...], orn: tuple[float, ...]) -> None:
        """The world moved a body."""
        b = self.bodies.get(body)
        if b is None:
            return
        b.pos, b.orn = tuple(pos), tuple(orn)
        self._pos[self._index[body]] = b.pos
        if b.mirror is not None:
            p.resetBasePositionAndOrientation(b.mirror, b.pos, b.orn, physicsClientId=self.client)
            if self.culler is not None:
                self.culler.moved(b.mirror, b.pos)

    # -- rendering -------------------------------------------------------------------------
    def sync(self, eye: np.ndarray) -> None:
        """Add the bodies that may be within the far plane of ``eye``; drop those far beyond it."""
        if self.client < 0:
            self.client = p.connect(p.DIRECT)
            if self.client < 0:
                raise RuntimeError("cannot connect a pybullet client for rendering")
            if self.view_cull:
                self.culler = ViewCuller(self.client)
        for wid in self._tracked:
            b = self.bodies[wid]
            pos, orn = p.getBasePositionAndOrientation(wid, physicsClientId=self.source)
            if pos != b.pos or orn != b.orn:
                self.moved(wid, tuple(pos), tuple(orn))
        n = len(self._ids)
        gap = np.linalg.norm(self._pos[:n] - np.asarray(eye[:3], dtype=float), axis=1) - self._rad[:n]
        want = gap <= self.far + MARGIN
        drop = gap > self.far + 3.0 * MARGIN
        held = self._held[:n]
        for i in np.flatnonzero(want & ~held):
            wid = self._ids[i]
            self._add(wid, self.bodies[wid])
            held[i] = True
        for i in np.flatnonzero(drop & held):
            b = self.bodies[self._ids[i]]
            p.removeBody(b.mirror, physicsClientId=self.client)
            if self.culler is not None:
                self.culler.forget(b.mirror)
            self._lut[b.mirror] = -1
            b.mirror = None
            held[i] = False
            self.stats.removed += 1
        self.stats.frames += 1
        self.stats.held = int(held.sum())

    def segmentation_to_world(self, seg: np.ndarray) -> np.ndarray:
        """Map render-client body ids (>= 0) in a segmentation image to the world client's ids."""
        out = np.full(seg.shape, -1, dtype=np.int32)
        ok = seg >= 0
        out[ok] = self._lut[np.minimum(seg[ok], len(self._lut) - 1)]
        return out

    def close(self) -> None:
        """Disconnect the render client."""
        if self.client >= 0:
            try:
                p.disconnect(physicsClientId=self.client)
            except p.error:
                pass
            self.client = -1
            self.culler = None

    # -- internals -------------------------------------------------------------------------
    def _mirror_shape(self, shape: int) -> int:
        if shape not in self._shape_map:
            r = self.shapes[shape]
            if r.array:
                sid = p.createVisualShapeArray(physicsClientId=self.client, **r.kwargs)
            else:
                sid = p.createVisualShape(physicsClientId=self.client, **r.kwargs)
            self._shape_map[shape] = sid
        return self._shape_map[shape]

    def _mirror_texture(self, texture_id: int) -> int:
        if texture_id not in self._texture_map:
            self._texture_map[texture_id] = p.loadTexture(self.texture_files[texture_id], physicsClientId=self.client)
        return self._texture_map[texture_id]

    def _add(self, wid: int, b: _Body) -> None:
        rb = p.createMultiBody(0, -1, self._mirror_shape(b.shape), basePosition=list(b.pos),
                               baseOrientation=list(b.orn), physicsClientId=self.client)
        if b.texture is not None:
            p.changeVisualShape(rb, -1, textureUniqueId=self._mirror_texture(b.texture), rgbaColor=[1, 1, 1, 1],
                                physicsClientId=self.client)
        if rb >= len(self._lut):
            grown = np.full(max(2 * len(self._lut), rb + 1), -1, dtype=np.int32)
            grown[: len(self._lut)] = self._lut
            self._lut = grown
        self._lut[rb] = wid
        b.mirror = rb
        if self.culler is not None and not b.tracked:
            self.culler.register(rb, b.pos, b.radius)
        self.stats.added += 1


__all__ = ["RenderMirror", "ShapeRecipe", "MirrorStats", "recipe_radius", "MARGIN"]
