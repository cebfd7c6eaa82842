"""A detector for the simulator that sees only what the camera sees.

Boxes come from the renderer's segmentation image of the frame itself (one box per body id
present, occlusion included), so a door behind a person or half outside the image gives the
box a real detector would. Confidence falls with distance (from depth), obliqueness (the surface
normal fitted to the object's unprojected pixels against the view ray) and partial visibility
(box touching the image border, few pixels). A seeded error model adds what a real open-vocabulary
detector does: posters reported as ``directions sign`` or ``room label`` (the paper's most common
failure, Sec. 4 "Failure analysis"), missed detections, box jitter and low-confidence clutter.
Scores follow an OWL-like scale (small for signs and labels), so the paper's thresholds apply.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from reasonnav.perception.detector import LABELS, Detection, check_frame
from reasonnav.perception.filters import plane_normal, unproject_pixels
from reasonnav.types import CameraFrame

#: World registry label of distractor plates.
POSTER = "poster"

#: (width, height) of the stream the pixel settings of :class:`SimDetectorConfig` are given for; the
#: detector rescales them to the size of each frame (counts by area, lengths by width).
REFERENCE_RESOLUTION: tuple[int, int] = (320, 240)

#: World labels the simulator reports as themselves.
TRUE_LABELS: frozenset[str] = frozenset(LABELS)


def _default_peaks() -> dict[str, float]:
    # OWL-ViT-like scores for a clear, close, frontal view: people and doors score high, text
    # plates low (hence the paper's 0.03 / 0.04 thresholds for signs and labels).
    return {
        "door": 0.6,
        "person": 0.7,
        "directions sign": 0.2,
        "room label": 0.15,
        "elevator": 0.55,
        "button panel": 0.2,
    }


@dataclass
class SimDetectorConfig:
    """Visibility and error model of :class:`SimDetector`.

    Attributes:
        peak_confidence: score for a close, frontal, fully visible object, per label.
        min_pixels: bodies with fewer visible pixels are not detected (pixel settings are given for
            the 320x240 reference stream and scaled to each frame: counts by area, lengths by width).
        full_pixels: pixel count from which size no longer lowers the score.
        near_range: metres; no distance penalty up to here.
        max_range: metres; score reaches zero here (linear in between).
        oblique_floor: score factor for an edge-on view (1 for frontal, linear in cos(angle)).
        min_view_cos: views more oblique than this cosine are not detected (plates seen edge-on).
        border_factor: score factor when the box touches the image border (partly out of view).
        confidence_noise: relative standard deviation of multiplicative score noise.
        drop_rate: probability of missing a detectable object in a frame.
        box_jitter_px: standard deviation of box corner noise, pixels.
        poster_false_positive_rate: probability per frame that a visible poster is reported.
        poster_as_sign_fraction: share of those reports labelled ``directions sign`` (rest ``room label``).
        poster_confidence_factor: poster reports score this times a true object's score.
        clutter_rate: mean number of spurious boxes per frame (Poisson).
        clutter_confidence: (low, high) uniform score range of clutter.
        clutter_size_px: (low, high) uniform side length range of clutter boxes, pixels.
        box_only: report a box, a label and a score only, like OWL-ViT (no instance mask: the
            paper's filters then unproject the box, see ``perception/filters.py``).
        confusion: world label -> {reported label: probability per frame}; a report as ``poster``
            (not a query label) is a miss (a sign or plate taken for a poster), any other label a
            confusion (an elevator door reported as ``door``).
        grazing_cos: view cosines below this (but above ``min_view_cos``) are dropped with a
            probability rising linearly from 0 here to 1 at ``min_view_cos`` (grazing views).
        occlusion_visible: an object whose pixels are less than this share of its box's pixels
            that are not behind it (the rest: something at least ``occluder_margin`` nearer, e.g. a
            person in front of a door) is dropped with a probability rising linearly to 1 at
            nothing visible. What shows through a doorway lies behind the door and does not count,
            so an open door frame is not "occluded" by its own opening.
        occluder_margin: metres nearer than the object's median depth for a pixel to occlude it.
        wall_door_rate: mean number per frame (Poisson) of wall or window panels reported as a
            ``door``: a door-wide column band of an unlabelled surface, its full visible height.
        wall_door_confidence: (low, high) score factor of those reports, times the door's peak.
    """

    peak_confidence: dict[str, float] = field(default_factory=_default_peaks)
    min_pixels: int = 30
    full_pixels: int = 300
    near_range: float = 3.0
    max_range: float = 9.0
    oblique_floor: float = 0.5
    min_view_cos: float = 0.1
    border_factor: float = 0.7
    confidence_noise: float = 0.1
    drop_rate: float = 0.08
    box_jitter_px: float = 2.0
    poster_false_positive_rate: float = 0.3
    poster_as_sign_fraction: float = 0.7
    poster_confidence_factor: float = 0.8
    clutter_rate: float = 0.3
    clutter_confidence: tuple[float, float] = (0.005, 0.06)
    clutter_size_px: tuple[int, int] = (12, 120)
    box_only: bool = False
    confusion: dict[str, dict[str, float]] = field(default_factory=dict)
    grazing_cos: float = 0.0
    occlusion_visible: float = 0.0
    occluder_margin: float = 0.3
    wall_door_rate: float = 0.0
    wall_door_confidence: tuple[float, float] = (0.3, 0.8)

    @classmethod
    def paper(cls) -> SimDetectorConfig:
        """The ``paper`` realism preset: boxes only, OWL-ViT's confusions, grazing and occlusion misses.

        The paper's real-world failures are led by incorrect (33 %) and missed (27 %) detections
        (Table 3); its detector is NanoOWL (OWL-ViT), which returns boxes and scores only. The
        miss model is set from that evidence rather than guessed harder:

        * Incorrect detections come at least as often as misses (33 % vs 27 %), so per frame a
          door is missed about as often as something else is reported as one (``bench
          perception``: door recall 0.72, precision 0.81 in this preset, from 0.90 / 0.95 easy).
        * OWL-ViT finds doors seen at moderate angles; a door turns into a sliver only past ~70
          deg. Grazing misses therefore start at ``grazing_cos`` 0.3 (72.5 deg off the door's
          normal) and reach certainty at ``min_view_cos`` 0.1 (84 deg), the easy preset's hard
          limit. A door's angle is taken from the wall beside its frame (:meth:`wall_view_cos`):
          the plane fitted to the door body mixes the frame with the open leaf behind it and reads
          frontal doors at cos ~0.5.
        * Occlusion is what hides the object, not a sparse box: a door frame's box is mostly
          opening (fill < 0.5 in 65 % of unoccluded door views of the hospital drive), so the
          test is the share of the box's pixels not behind the object that belong to it
          (:meth:`visible_share`); OWL-ViT finds objects about half hidden, so misses start below
          ``occlusion_visible`` 0.5 and are certain at nothing visible.
        * ``drop_rate`` 0.12: random misses at any view (against 0.08 easy).

        An earlier setting (``grazing_cos`` 0.45 on the door body's own plane fit, box fill
        below 0.5 as "occlusion") kept door recall at 0.32: frontal, unoccluded doors were dropped.
        """
        return cls(
            drop_rate=0.12,
            box_jitter_px=3.0,
            poster_false_positive_rate=0.35,
            poster_as_sign_fraction=0.6,
            clutter_rate=0.4,
            box_only=True,
            confusion={
                "directions sign": {POSTER: 0.1},
                "room label": {POSTER: 0.08},
                "elevator": {"door": 0.15},
            },
            min_view_cos=0.1,
            grazing_cos=0.3,
            occlusion_visible=0.5,
            wall_door_rate=0.08,
        )

    @classmethod
    def default(cls) -> SimDetectorConfig:
        """The realistic preset: distance/angle falloff and every error source on."""
        return cls()

    @classmethod
    def ideal(cls) -> SimDetectorConfig:
        """No errors: every visible object within range is found with a high score."""
        return cls(
            peak_confidence={label: 0.9 for label in LABELS},
            full_pixels=30,
            near_range=8.0,
            max_range=12.0,
            oblique_floor=1.0,
            min_view_cos=0.0,
            border_factor=1.0,
            confidence_noise=0.0,
            drop_rate=0.0,
            box_jitter_px=0.0,
            poster_false_positive_rate=0.0,
            clutter_rate=0.0,
        )

    def __post_init__(self) -> None:
        for name in ("drop_rate", "poster_false_positive_rate", "poster_as_sign_fraction", "grazing_cos",
                     "occlusion_visible"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"SimDetectorConfig.{name} must be within [0, 1], got {v}")
        if self.wall_door_rate < 0:
            raise ValueError(f"SimDetectorConfig.wall_door_rate must be >= 0, got {self.wall_door_rate}")
        for world_label, row in self.confusion.items():
            if world_label not in TRUE_LABELS and world_label != POSTER:
                raise ValueError(f"SimDetectorConfig.confusion: unknown world label {world_label!r}")
            bad = [k for k in row if k not in TRUE_LABELS and k != POSTER]
            if bad or not 0.0 <= sum(row.values()) <= 1.0 or any(v < 0 for v in row.values()):
                raise ValueError(f"SimDetectorConfig.confusion[{world_label!r}] needs labels from "
                                 f"{sorted(TRUE_LABELS)} or {POSTER!r} and probabilities summing to at most 1, "
                                 f"got {row}")
        if not 0.0 < self.near_range <= self.max_range:
            raise ValueError(
                f"SimDetectorConfig needs 0 < near_range <= max_range, got {self.near_range}, {self.max_range}"
            )
        unknown = set(self.peak_confidence) - set(LABELS)
        if unknown:
            raise ValueError(f"SimDetectorConfig.peak_confidence has unknown labels {sorted(unknown)}; use {LABELS}")


def decode_segmentation(seg: np.ndarray) -> np.ndarray:
    """Body ids from a pybullet segmentation image (link bits removed; -1 stays background)."""
    s = seg.astype(np.int64)
    return np.where(s >= 0, s & ((1 << 24) - 1), -1)


def _area(b: tuple[float, float, float, float]) -> float:
    return max(0.0, b[2] - b[0]) * max(0.0, b[3] - b[1])


def merge_contained(dets: list[Detection], ratio: float = 0.8) -> list[Detection]:
    """Merge same-label boxes mostly inside a bigger one (an object built of several bodies).

    A detector sees an elevator's frame and its two door panels as one elevator; this is the
    containment form of non-maximum suppression. People are never merged (one may stand in
    front of another).

    Args:
        dets: detections of one frame.
        ratio: share of the smaller box's area that must lie inside the bigger box.

    Returns:
        The detections with merged ones replaced by their union (mask and box), keeping the
        bigger box's source id and the best confidence.
    """
    order = sorted(range(len(dets)), key=lambda i: -_area(dets[i].box))
    kept: list[Detection] = []
    for i in order:
        d = dets[i]
        host = None
        if d.label != "person":
            for k in kept:
                if k.label != d.label:
                    continue
                ib = (max(k.box[0], d.box[0]), max(k.box[1], d.box[1]),
                      min(k.box[2], d.box[2]), min(k.box[3], d.box[3]))
                if _area(ib) >= ratio * _area(d.box):
                    host = k
                    break
        if host is None:
            kept.append(Detection(d.label, d.box, d.confidence, d.source_id,
                                  None if d.mask is None else d.mask.copy()))
            continue
        host.box = (min(host.box[0], d.box[0]), min(host.box[1], d.box[1]), max(host.box[2], d.box[2]),
                    max(host.box[3], d.box[3]))
        host.confidence = max(host.confidence, d.confidence)
        if host.mask is not None and d.mask is not None:
            host.mask |= d.mask
    return kept


class SimDetector:
    """Segmentation-based detector for the pybullet world.

    Args:
        labels: body id -> world label (``door``, ``room label``, ``directions sign``, ``person``,
            ``elevator``, ``button panel`` or ``poster``); other bodies are never detected.
        config: visibility and error model (:meth:`SimDetectorConfig.default` when omitted).
        seed: seeds the error model.
    """

    def __init__(self, labels: dict[int, str], config: SimDetectorConfig | None = None, seed: int = 0) -> None:
        bad = {k: v for k, v in labels.items() if v not in TRUE_LABELS and v != POSTER}
        if bad:
            raise ValueError(f"SimDetector: unknown world labels {bad}; expected one of {sorted(TRUE_LABELS)} or "
                             f"{POSTER!r}")
        self.world_labels = dict(labels)
        self.config = config or SimDetectorConfig.default()
        self.labels: tuple[str, ...] = LABELS
        self.rng = np.random.default_rng(seed)
        self._view_cos = 1.0  # view cosine of the last :meth:`_visibility` call (1: frontal or unknown)

    # -- visibility ---------------------------------------------------------------------------
    def visibility(self, frame: CameraFrame, mask: np.ndarray, label: str) -> tuple[float, float, float, bool]:
        """Score factors for one body's visible pixels.

        Args:
            frame: the frame.
            mask: HxW bool array of the body's pixels.
            label: the label it is reported as.

        Returns:
            (distance factor, obliqueness factor, visibility factor, detectable). Detectable is
            False when the body has no valid depth or is seen edge-on.
        """
        rows = np.nonzero(mask.any(axis=1))[0]
        cols = np.nonzero(mask.any(axis=0))[0]
        if len(rows) == 0:
            return 0.0, 0.0, 0.0, False
        box = (slice(int(rows[0]), int(rows[-1]) + 1), slice(int(cols[0]), int(cols[-1]) + 1))
        return self._visibility(frame, mask[box], box, label)

    def _visibility(self, frame: CameraFrame, local: np.ndarray, box: tuple[slice, slice],
                    label: str) -> tuple[float, float, float, bool]:
        """:meth:`visibility` on the body's bounding box: ``local`` is the mask inside ``box`` (row, col slices)."""
        cfg = self.config
        vs, us = np.nonzero(local)
        vs = vs + box[0].start
        us = us + box[1].start
        d = frame.depth[vs, us]
        ok = np.isfinite(d) & (d > 0.05)
        if ok.sum() < 3:
            return 0.0, 0.0, 0.0, False
        vs, us, d = vs[ok], us[ok], d[ok].astype(np.float64)
        dist = float(np.median(d))
        f_d = 1.0 if dist <= cfg.near_range else max(0.0, (cfg.max_range - dist) / (cfg.max_range - cfg.near_range))
        f_o = 1.0
        self._view_cos = 1.0
        if label != "person":
            idx = np.arange(len(d)) if len(d) <= 600 else np.linspace(0, len(d) - 1, 600).astype(int)
            pts = unproject_pixels(frame, us[idx], vs[idx], d[idx])
            n = plane_normal(pts)
            if n is not None:
                ray = pts.mean(axis=0) - frame.world_T_cam[:3, 3]
                ray /= max(np.linalg.norm(ray), 1e-9)
                c = abs(float(n @ ray))
                self._view_cos = c
                if c < cfg.min_view_cos:
                    return f_d, 0.0, 0.0, False
                f_o = cfg.oblique_floor + (1.0 - cfg.oblique_floor) * c
        h, w = frame.depth.shape
        # The box's edges hold mask pixels, so the mask touches the image border iff its box does.
        touches = box[0].start == 0 or box[0].stop == h or box[1].start == 0 or box[1].stop == w
        full_pixels = cfg.full_pixels * self._area_scale(frame)
        f_v = (cfg.border_factor if touches else 1.0) * min(1.0, math.sqrt(len(d) / max(full_pixels, 1)))
        return f_d, f_o, f_v, True

    @staticmethod
    def _area_scale(frame: CameraFrame) -> float:
        """Pixel-count thresholds are given for the 320x240 reference stream: scale by the frame's area."""
        h, w = frame.depth.shape
        return (w * h) / float(REFERENCE_RESOLUTION[0] * REFERENCE_RESOLUTION[1])

    def _box(self, box: tuple[slice, slice], shape: tuple[int, int]) -> tuple[float, float, float, float]:
        """The detection box (u0, v0, u1, v1) of a body's bounding slices, with the configured jitter."""
        out = np.array([box[1].start, box[0].start, box[1].stop, box[0].stop], dtype=float)
        if self.config.box_jitter_px > 0:
            scale = shape[1] / float(REFERENCE_RESOLUTION[0])
            out += self.rng.normal(0.0, self.config.box_jitter_px * scale, 4)
        h, w = shape
        out[[0, 2]] = np.clip(out[[0, 2]], 0, w)
        out[[1, 3]] = np.clip(out[[1, 3]], 0, h)
        out[2] = max(out[2], out[0] + 1.0)
        out[3] = max(out[3], out[1] + 1.0)
        return (float(out[0]), float(out[1]), float(out[2]), float(out[3]))

    # -- detection ----------------------------------------------------------------------------
    def detect(self, frame: CameraFrame) -> list[Detection]:
        """Detections of every labelled body visible in the frame, with the error model applied.

        Bodies are found with one pass over the segmentation (their bounding slices); each body's
        pixels are then only looked at inside its own box.
        """
        check_frame(frame, need_segmentation=True)
        cfg = self.config
        ids = decode_segmentation(frame.segmentation)
        shape = ids.shape
        out: list[Detection] = []
        area_scale = self._area_scale(frame)
        min_pixels = cfg.min_pixels * area_scale
        top = int(ids.max()) if ids.size else -1
        slices = ndimage.find_objects(ids + 1, max_label=top + 1) if top >= 0 else []
        # Ascending body ids (the order of the error model's random draws); slice i is body i.
        present = [b for b, sl in enumerate(slices) if sl is not None and b in self.world_labels]
        for body in present:
            box = slices[body]
            world_label = self.world_labels[body]
            local = ids[box] == body
            count = int(local.sum())
            if count < min_pixels:
                continue
            if world_label == POSTER:
                if self.rng.random() >= cfg.poster_false_positive_rate:
                    continue
                label = "directions sign" if self.rng.random() < cfg.poster_as_sign_fraction else "room label"
                factor = cfg.poster_confidence_factor
            else:
                if cfg.drop_rate > 0 and self.rng.random() < cfg.drop_rate:
                    continue
                label, factor = world_label, 1.0
                row = cfg.confusion.get(world_label)
                if row:  # drawn only when configured: the easy preset's draws stay as they were
                    label = self._confuse(world_label, row)
                    if label == POSTER:
                        continue  # taken for a poster: not a query label, so a miss
            f_d, f_o, f_v, ok = self._visibility(frame, local, box, label)
            if not ok:
                continue
            if self._missed(frame, local, box, label, ids):
                continue
            conf = cfg.peak_confidence.get(label, 0.5) * factor * f_d * f_o * f_v
            if cfg.confidence_noise > 0:
                conf *= max(0.0, 1.0 + self.rng.normal(0.0, cfg.confidence_noise))
            conf = float(np.clip(conf, 0.0, 1.0))
            if conf <= 0.0:
                continue
            mask = None
            if not cfg.box_only:
                mask = np.zeros(shape, dtype=bool)
                mask[box] = local
            out.append(Detection(label=label, box=self._box(box, shape), confidence=conf, source_id=body, mask=mask))
        out = merge_contained(out)
        if cfg.wall_door_rate > 0:
            out.extend(self._wall_doors(ids, slices))
        out.extend(self._clutter(frame))
        return out

    def _confuse(self, world_label: str, row: dict[str, float]) -> str:
        """The label a body of ``world_label`` is reported as this frame (``row``: confusion probabilities)."""
        r = self.rng.random()
        acc = 0.0
        for reported, prob in row.items():
            acc += prob
            if r < acc:
                return reported
        return world_label

    def _missed(self, frame: CameraFrame, local: np.ndarray, box: tuple[slice, slice], label: str,
                ids: np.ndarray) -> bool:
        """Grazing-angle and occlusion misses (off unless configured; draws only when they apply)."""
        cfg = self.config
        view_cos = self._view_cos
        if label == "door" and cfg.grazing_cos > cfg.min_view_cos and view_cos < cfg.grazing_cos:
            # A door body is its frame plus the open leaf behind it, whose plane fit reads too
            # oblique; the wall on either side of the frame gives the door's plane.
            wall = self.wall_view_cos(frame, ids, box)
            view_cos = view_cos if wall is None else wall
        if cfg.grazing_cos > cfg.min_view_cos and view_cos < cfg.grazing_cos:
            p_miss = min(1.0, (cfg.grazing_cos - view_cos) / (cfg.grazing_cos - cfg.min_view_cos))
            if self.rng.random() < p_miss:
                return True
        if cfg.occlusion_visible > 0 and float(local.mean()) < cfg.occlusion_visible:
            visible = self.visible_share(frame, local, box)
            if visible < cfg.occlusion_visible and self.rng.random() < 1.0 - visible / cfg.occlusion_visible:
                return True
        return False

    def wall_view_cos(self, frame: CameraFrame, ids: np.ndarray, box: tuple[slice, slice]) -> float | None:
        """|cos| between the view ray and the plane of the unlabelled surface beside a box (None: too little).

        Uses the columns just left and right of the box (a tenth of its width, at least 3 px) over
        its middle half in height: for a door, the wall it sits in.
        """
        h, w = ids.shape
        v0, v1 = box[0].start, box[0].stop
        u0, u1 = box[1].start, box[1].stop
        k = max(3, (u1 - u0) // 10)
        rows = slice(v0 + (v1 - v0) // 4, v1 - (v1 - v0) // 4)
        vs_all, us_all = [], []
        for cols in (slice(max(0, u0 - k), u0), slice(u1, min(w, u1 + k))):
            sub = ids[rows, cols]
            if sub.size == 0:
                continue
            wall = np.isin(sub, list(self.world_labels), invert=True) & (sub >= 0)
            vv, uu = np.nonzero(wall)
            vs_all.append(vv + rows.start)
            us_all.append(uu + cols.start)
        if not vs_all:
            return None
        vs, us = np.concatenate(vs_all), np.concatenate(us_all)
        d = frame.depth[vs, us]
        ok = np.isfinite(d) & (d > 0.05)
        if ok.sum() < 12:
            return None
        vs, us, d = vs[ok], us[ok], d[ok].astype(np.float64)
        pts = unproject_pixels(frame, us, vs, d)
        n = plane_normal(pts)
        if n is None:
            return None
        ray = pts.mean(axis=0) - frame.world_T_cam[:3, 3]
        ray /= max(np.linalg.norm(ray), 1e-9)
        return abs(float(n @ ray))

    def visible_share(self, frame: CameraFrame, local: np.ndarray, box: tuple[slice, slice]) -> float:
        """Object pixels / (object pixels + pixels in its box at least ``occluder_margin`` nearer than it).

        1 for an object nothing stands in front of, whatever its box's fill (a door frame's
        opening shows the room behind it); falls as a nearer body covers it.
        """
        depth = frame.depth[box]
        valid = np.isfinite(depth) & (depth > 0.05)  # 0 is a hole of the noisy depth model
        own = depth[local & valid]
        if own.size == 0:
            return 1.0
        near = ~local & valid & (depth < float(np.median(own)) - self.config.occluder_margin)
        n_own = float(local.sum())
        return n_own / (n_own + float(near.sum()))

    def _wall_doors(self, ids: np.ndarray, slices: list) -> list[Detection]:
        """Wall or window panels reported as doors: a column band of an unlabelled surface in view."""
        cfg = self.config
        h, w = ids.shape
        out: list[Detection] = []
        big = [b for b, sl in enumerate(slices)
               if sl is not None and b not in self.world_labels
               and (sl[0].stop - sl[0].start) * (sl[1].stop - sl[1].start) > 0.05 * h * w]
        for _ in range(int(self.rng.poisson(cfg.wall_door_rate))):
            if not big:
                break
            body = big[int(self.rng.integers(len(big)))]
            band = int(self.rng.uniform(0.08, 0.2) * w)
            u0 = int(self.rng.integers(0, max(w - band, 1)))
            rows = np.nonzero((ids[:, u0 : u0 + band] == body).any(axis=1))[0]
            if len(rows) < 0.2 * h:
                continue
            conf = cfg.peak_confidence.get("door", 0.5) * float(self.rng.uniform(*cfg.wall_door_confidence))
            out.append(Detection(label="door", box=(float(u0), float(rows[0]), float(u0 + band), float(rows[-1] + 1)),
                                 confidence=conf))
        return out

    def _clutter(self, frame: CameraFrame) -> list[Detection]:
        cfg = self.config
        if cfg.clutter_rate <= 0:
            return []
        out = []
        scale = frame.width / float(REFERENCE_RESOLUTION[0])
        lo, hi = cfg.clutter_size_px[0] * scale, cfg.clutter_size_px[1] * scale
        for _ in range(int(self.rng.poisson(cfg.clutter_rate))):
            side_w = float(self.rng.uniform(lo, hi))
            side_h = float(self.rng.uniform(lo, hi))
            u0 = float(self.rng.uniform(0, max(frame.width - side_w, 1)))
            v0 = float(self.rng.uniform(0, max(frame.height - side_h, 1)))
            label = LABELS[int(self.rng.integers(len(LABELS)))]
            conf = float(self.rng.uniform(*cfg.clutter_confidence))
            out.append(Detection(label=label, box=(u0, v0, u0 + side_w, v0 + side_h), confidence=conf))
        return out
