"""Arrow-glyph direction from its shape (the offline sign reader, prompt 3).

A sign row starts with a filled block arrow (shaft + triangular head, :mod:`reasonnav.sim.textures`)
pointing left, right, up (``forward``) or down (``backwards``). Its direction is read from the
glyph's silhouette, not from any text:

1. The blob is cropped to its bounding box and resampled to a square, which undoes the horizontal
   squeeze of a sign seen at an angle (and any residual aspect error of the rectification).
2. The arrow's axis is its mirror-symmetry axis: a left/right arrow is symmetric under an up-down
   flip, an up/down arrow under a left-right flip (compared by intersection over union).
3. Along the axis, the head half holds more ink than the shaft half (for the texture's glyph the
   ratio is about 1.45): the tip points to the heavier half. This is the first moment of the
   silhouette about the bounding-box centre.
4. Agreement check: the two deepest convexity defects of the contour (where shaft meets head) lie
   on the head side of the centre; when they disagree with the mass, the confidence is lowered.
"""

from __future__ import annotations

import cv2
import numpy as np

#: Direction names, as in the prompt-3 dict.
DIRECTIONS: tuple[str, ...] = ("left", "right", "forward", "backwards")

_SIZE = 64


class ArrowError(ValueError):
    """The blob is not a recognisable arrow glyph."""


def _normalise(mask: np.ndarray) -> np.ndarray:
    """Crop a binary mask to its bounding box and resample it to a _SIZE x _SIZE square."""
    m = np.asarray(mask).astype(bool)
    ys, xs = np.nonzero(m)
    if len(xs) < 12:
        raise ArrowError(f"arrow blob too small ({len(xs)} pixels)")
    y0, y1, x0, x1 = ys.min(), ys.max() + 1, xs.min(), xs.max() + 1
    if (y1 - y0) < 4 or (x1 - x0) < 4:
        raise ArrowError(f"arrow blob too thin ({x1 - x0} x {y1 - y0} px)")
    crop = m[y0:y1, x0:x1].astype(np.float32)
    sq = cv2.resize(crop, (_SIZE, _SIZE), interpolation=cv2.INTER_LINEAR)
    return sq > 0.5


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    inter = float(np.logical_and(a, b).sum())
    union = float(np.logical_or(a, b).sum())
    return inter / union if union else 0.0


def _tip_side(sq: np.ndarray, horizontal: bool) -> float:
    """+1 / -1: the side of the centre the two deepest convexity defects lie on (0 when unsure)."""
    contours, _ = cv2.findContours(sq.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return 0.0
    c = max(contours, key=cv2.contourArea)
    vote = 0.0
    hull_idx = cv2.convexHull(c, returnPoints=False)
    if hull_idx is not None and len(hull_idx) >= 4:
        try:
            defects = cv2.convexityDefects(c, hull_idx)
        except cv2.error:
            defects = None
        if defects is not None and len(defects) >= 2:
            defects = np.asarray(defects).reshape(-1, 4)
            deepest = defects[np.argsort(-defects[:, 3])[:2], 2]
            pts = c[deepest, 0, :].astype(float)
            coord = pts[:, 0] if horizontal else pts[:, 1]
            vote += float(np.sign(coord.mean() - (_SIZE - 1) / 2.0))
    return vote


def classify_arrow(mask: np.ndarray) -> tuple[str, float]:
    """Direction of a filled arrow glyph.

    Args:
        mask: HxW binary image (non-zero = glyph), in the frame of the (rectified) sign, row 0 at
            the top.

    Returns:
        (direction, confidence): direction one of :data:`DIRECTIONS` (``forward`` = pointing up,
        ``backwards`` = pointing down), confidence in 0..1.

    Raises:
        ArrowError: the blob is too small or has no clear axis / head.
    """
    sq = _normalise(mask)
    sym_h = _iou(sq, sq[::-1, :])  # symmetric under up-down flip -> horizontal axis (left/right)
    sym_v = _iou(sq, sq[:, ::-1])  # symmetric under left-right flip -> vertical axis (up/down)
    horizontal = sym_h >= sym_v
    if max(sym_h, sym_v) < 0.6:
        raise ArrowError(f"glyph has no mirror axis (symmetry {sym_h:.2f} / {sym_v:.2f})")
    half = _SIZE // 2
    if horizontal:
        first, second = float(sq[:, :half].sum()), float(sq[:, half:].sum())  # left half, right half
    else:
        first, second = float(sq[:half, :].sum()), float(sq[half:, :].sum())  # top half, bottom half
    ratio = (second + 1.0) / (first + 1.0)
    side = 1.0 if ratio > 1.0 else -1.0
    strength = abs(np.log(ratio))
    if strength < 0.08:
        raise ArrowError(f"glyph has no heavier half (mass ratio {ratio:.2f}): not an arrow")
    check = _tip_side(sq, horizontal)
    if horizontal:
        direction = "right" if side > 0 else "left"
    else:
        direction = "backwards" if side > 0 else "forward"
    axis_margin = abs(sym_h - sym_v)
    conf = float(np.clip(0.5 + 0.8 * axis_margin + 0.6 * strength, 0.0, 1.0))
    if check != 0.0 and np.sign(check) != side:
        conf *= 0.6  # the defects disagree with the mass: keep the mass's answer, trust it less
    return direction, round(conf, 3)
