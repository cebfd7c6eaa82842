"""Text reading for the offline backend: one shared RapidOCR engine, and label / sign readers.

The OCR model ships inside the ``rapidocr`` wheel (PP-OCR det + rec, run by onnxruntime on the
CPU). The engine is loaded once, lazily, on first use (about 2-3 s) and shared by every caller
under a lock (RapidOCR keeps per-call flags on the engine object, so calls must not interleave).

Readers:

* :func:`read_text` - generic detection + recognition on any image.
* :func:`read_label` - room label plates (prompt 2): find the plate by colour, rectify it,
  recognise its text, pick the room-number token; ``-1`` when no plate or only part of one is
  visible, ``-2`` when a plate is visible but cannot be read.
* :func:`read_sign` - directional signs (prompt 3): find the plate, rectify it, split it into
  rows, recognise each row's arrow glyph by its shape (:mod:`reasonnav.vlm.arrows`) and OCR
  the row text.

The plate designs are those of :mod:`reasonnav.sim.textures` (dark blue label plate with white
digits; white sign with a dark green border, one filled arrow glyph and black text per row).
All images are HxWx3 uint8 RGB.
"""

from __future__ import annotations

import difflib
import logging
import re
import threading
import unicodedata
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from reasonnav.labels import parse_label
from reasonnav.vlm.arrows import ArrowError, classify_arrow

log = logging.getLogger(__name__)

_ENGINE: Any = None
_ENGINE_LOCK = threading.Lock()  # guards creation and every call (RapidOCR is not re-entrant)

#: Highest confidence the offline reader ever reports ("be more conservative with your estimates").
MAX_CONFIDENCE = 0.95


class OcrError(RuntimeError):
    """The OCR engine could not be loaded or failed on an image."""


def _check_image(image: np.ndarray, who: str) -> np.ndarray:
    """Validate an RGB image argument; grayscale is promoted to 3 channels."""
    if not isinstance(image, np.ndarray):
        raise TypeError(f"{who}: expected an HxWx3 uint8 numpy image, got {type(image).__name__}")
    if image.ndim == 2:
        image = np.repeat(image[:, :, None], 3, axis=2)
    if image.ndim != 3 or image.shape[2] not in (3, 4) or image.shape[0] < 2 or image.shape[1] < 2:
        raise ValueError(f"{who}: expected an HxWx3 image, got shape {image.shape}")
    if image.dtype != np.uint8:
        raise ValueError(f"{who}: expected dtype uint8, got {image.dtype}")
    return np.ascontiguousarray(image[:, :, :3])


def engine() -> Any:
    """The shared RapidOCR engine, created on first use.

    Raises:
        OcrError: rapidocr / onnxruntime missing or its models cannot be loaded.
    """
    global _ENGINE
    if _ENGINE is None:
        with _ENGINE_LOCK:
            if _ENGINE is None:
                try:
                    from rapidocr import RapidOCR

                    _ENGINE = RapidOCR(
                        params={
                            "Global.log_level": "error",
                            # Cap the detector's input size: the default upsamples small images to 736 px.
                            "Det.limit_type": "max",
                            "Det.limit_side_len": 960,
                            # One onnxruntime thread: its default pool spins idle threads, which tripled
                            # the CPU of a plate reading (61 -> 22 ms, 960x720 det+rec 1130 -> 790 ms) for
                            # no gain in a process that already keeps the cores busy.
                            "EngineConfig.onnxruntime.intra_op_num_threads": 1,
                            "EngineConfig.onnxruntime.inter_op_num_threads": 1,
                        }
                    )
                except Exception as exc:  # noqa: BLE001 - report any load failure the same way
                    raise OcrError(
                        f"could not load the RapidOCR engine (pip install rapidocr onnxruntime): {exc}"
                    ) from exc
    return _ENGINE


def read_text(image: np.ndarray, min_score: float = 0.5) -> list[tuple[str, float, np.ndarray]]:
    """Detect and recognise all text in an image.

    Args:
        image: HxWx3 uint8 RGB.
        min_score: drop results the recogniser scores below this (0..1).

    Returns:
        ``(text, confidence, box)`` per text line; ``box`` is a 4x2 float array of pixel corners
        (clockwise from top-left). Empty when nothing is readable.
    """
    img = _check_image(image, "read_text")
    eng = engine()
    with _ENGINE_LOCK:
        out = eng(img[:, :, ::-1].copy(), use_det=True, use_cls=False, use_rec=True)
    if out is None or getattr(out, "txts", None) is None or getattr(out, "boxes", None) is None:
        return []
    results = []
    for text, score, box in zip(out.txts, out.scores, out.boxes, strict=False):
        if text and float(score) >= min_score:
            results.append((str(text), float(score), np.asarray(box, dtype=float)))
    return results


def recognize(crop: np.ndarray) -> tuple[str, float]:
    """Recognise one line of text in a crop that holds only that line (no detection step).

    Args:
        crop: HxWx3 uint8 RGB (dark text on a light background reads best).

    Returns:
        (text, score in 0..1); ``("", 0.0)`` when nothing is recognised.
    """
    img = _check_image(crop, "recognize")
    eng = engine()
    with _ENGINE_LOCK:
        out = eng(img[:, :, ::-1].copy(), use_det=False, use_cls=False, use_rec=True)
    txts = getattr(out, "txts", None) or ()
    scores = getattr(out, "scores", None) or ()
    if not txts:
        return "", 0.0
    return str(txts[0]).strip(), float(scores[0])


# ----------------------------------------------------------------------------------------------
# Plate finding and rectification
# ----------------------------------------------------------------------------------------------


@dataclass
class Plate:
    """A plate found in an image.

    Attributes:
        quad: 4x2 float32 corners (top-left, top-right, bottom-right, bottom-left), pixels.
        area: blob area in pixels.
        fill: blob area / quad area (1.0 for an unoccluded plate).
        touches_border: whether the blob touches the image border (the plate may be cut off).
        touches_all: whether it touches all four borders (a tight crop of the plate).
        width_px: mean of the top and bottom edge lengths, pixels.
        height_px: mean of the left and right edge lengths, pixels.
    """

    quad: np.ndarray
    area: float
    fill: float
    touches_border: bool
    touches_all: bool
    width_px: float
    height_px: float


def _order_quad(pts: np.ndarray) -> np.ndarray:
    """Order 4 points as top-left, top-right, bottom-right, bottom-left."""
    pts = np.asarray(pts, dtype=np.float32).reshape(4, 2)
    s = pts.sum(axis=1)
    d = pts[:, 1] - pts[:, 0]
    return np.array([pts[np.argmin(s)], pts[np.argmin(d)], pts[np.argmax(s)], pts[np.argmax(d)]], dtype=np.float32)


def _quad_from_contour(contour: np.ndarray) -> np.ndarray:
    """Four corners of a roughly quadrilateral blob (perspective view of a rectangle)."""
    hull = cv2.convexHull(contour)
    peri = cv2.arcLength(hull, True)
    for eps in (0.02, 0.04, 0.06, 0.08, 0.1):
        approx = cv2.approxPolyDP(hull, eps * peri, True)
        if len(approx) == 4:
            return _order_quad(approx.reshape(4, 2))
    # Fall back to the hull points extreme along the diagonals.
    return _order_quad_extremes(hull.reshape(-1, 2))


def _order_quad_extremes(pts: np.ndarray) -> np.ndarray:
    pts = pts.astype(np.float32)
    s = pts.sum(axis=1)
    d = pts[:, 1] - pts[:, 0]
    return np.array([pts[np.argmin(s)], pts[np.argmin(d)], pts[np.argmax(s)], pts[np.argmax(d)]], dtype=np.float32)


def _plate_from_mask(mask: np.ndarray, min_area: float) -> list[Plate]:
    """Plates (largest first) from a binary mask of plate-coloured pixels."""
    h, w = mask.shape
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    plates = []
    for c in contours:
        area = float(cv2.contourArea(c))
        if area < min_area:
            continue
        quad = _quad_from_contour(c)
        qarea = float(cv2.contourArea(quad.reshape(-1, 1, 2)))
        x, y, bw, bh = cv2.boundingRect(c)
        sides = [x <= 1, y <= 1, x + bw >= w - 1, y + bh >= h - 1]
        top = float(np.linalg.norm(quad[1] - quad[0]))
        bottom = float(np.linalg.norm(quad[2] - quad[3]))
        left = float(np.linalg.norm(quad[3] - quad[0]))
        right = float(np.linalg.norm(quad[2] - quad[1]))
        plates.append(
            Plate(
                quad=quad,
                area=area,
                fill=area / max(qarea, 1.0),
                touches_border=any(sides),
                touches_all=all(sides),
                width_px=(top + bottom) / 2.0,
                height_px=(left + right) / 2.0,
            )
        )
    plates.sort(key=lambda p: -p.area)
    return plates


def _rectify(image: np.ndarray, quad: np.ndarray, out_w: int, out_h: int) -> np.ndarray:
    """Warp the quad's inside to a frontal ``out_w`` x ``out_h`` image."""
    dst = np.array([[0, 0], [out_w - 1, 0], [out_w - 1, out_h - 1], [0, out_h - 1]], dtype=np.float32)
    m = cv2.getPerspectiveTransform(quad.astype(np.float32), dst)
    return cv2.warpPerspective(image, m, (out_w, out_h), flags=cv2.INTER_CUBIC, borderMode=cv2.BORDER_REPLICATE)


def _upscale(image: np.ndarray, factor: int) -> np.ndarray:
    """Upscale a small image (cubic) so its pixels are easier to analyse."""
    if factor <= 1:
        return image
    return cv2.resize(image, None, fx=factor, fy=factor, interpolation=cv2.INTER_CUBIC)


# ----------------------------------------------------------------------------------------------
# Room labels (prompt 2)
# ----------------------------------------------------------------------------------------------


def label_mask(image: np.ndarray) -> np.ndarray:
    """Pixels of the dark blue label-plate colour (robust to shading)."""
    img = image.astype(np.int16)
    r, g, b = img[:, :, 0], img[:, :, 1], img[:, :, 2]
    mask = (b >= 45) & (b - r >= 35) & (b - g >= 20) & (b > 1.6 * r)
    mask = mask.astype(np.uint8)
    # Close the holes the white digits leave, so the plate is one blob.
    k = max(3, int(round(min(image.shape[:2]) / 120)) | 1)
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, cv2.getStructuringElement(cv2.MORPH_RECT, (k, k)))
    return mask


def best_room_token(text: str) -> str | None:
    """The best room label in an OCR string (``"Room 3027"`` -> ``"3027"``, ``"B-219"``, ``"3.027"``).

    Parsed by :mod:`reasonnav.labels` (every format it knows); the label with the most digits
    wins; letters are upper-case, separators kept as printed.
    """
    fixed = text.replace("O", "0") if text.isupper() and any(c.isdigit() for c in text) else text
    lab = parse_label(fixed)
    return None if lab is None else str(lab)


@dataclass
class LabelResult:
    """A room-label reading.

    Attributes:
        value: the room number text, ``-1`` (no plate / only part of it) or ``-2`` (unreadable).
        confidence: 0..1, conservative.
        raw: the OCR text behind it.
        reason: why -1 / -2, or how it was read.
    """

    value: str | int
    confidence: float
    raw: str = ""
    reason: str = ""


def _expected_chars(glyph_w: float, glyph_h: float) -> float:
    """How many bold digits a text block of this size holds (DejaVu Sans Bold digit ~0.70 em wide)."""
    return glyph_w / max(glyph_h * 0.72, 1.0)


# Advance widths in digit widths (DejaVu Sans Bold: a digit is 0.696 em): a plate that prints
# "Room 126" is much wider than seven digits, and one that prints "1-101" a little narrower than five.
_WIDE = {"m": 1.5, "M": 1.4, "w": 1.3, "W": 1.6, " ": 0.5, "-": 0.6, ".": 0.55, ":": 0.55, "#": 1.2}
_NARROW = set("ijlfrtI!|")
# _expected_chars counts a digit as 1.215 (its ink measured against the cap height: 3027 -> 4.86).
_DIGIT_INK = 1.215


def _text_width(text: str) -> float:
    """How wide a text prints, in the units of :func:`_expected_chars`."""
    units = 0.0
    for c in text:
        if c in _WIDE:
            units += _WIDE[c]
        elif c in _NARROW:
            units += 0.55
        elif c.isupper():
            units += 1.12
        else:
            units += 1.0  # digits, lower case
    return units * _DIGIT_INK


def read_label(image: np.ndarray) -> LabelResult:
    """Read the room number on the label plate in a camera image (or a crop around one).

    Args:
        image: HxWx3 uint8 RGB.

    Returns:
        The reading (see :class:`LabelResult`).
    """
    img = _check_image(image, "read_label")
    h, w = img.shape[:2]
    plates = _plate_from_mask(label_mask(img), min_area=max(60.0, 1e-5 * h * w))
    if not plates:
        return _read_label_generic(img)
    # The plate nearest the image centre among the large ones (the camera was aimed at it).
    big = [p for p in plates if p.area >= 0.35 * plates[0].area]
    centre = np.array([w / 2.0, h / 2.0])
    plate = min(big, key=lambda p: float(np.linalg.norm(p.quad.mean(axis=0) - centre)))
    if plate.touches_border and not plate.touches_all:
        return LabelResult(-1, 0.6, reason="the label plate is cut off by the image border")
    if plate.fill < 0.75:
        return LabelResult(-1, 0.5, reason=f"the label plate is partly hidden (fill {plate.fill:.2f})")
    if plate.width_px < 24 or plate.height_px < 10:
        return LabelResult(-2, 0.5, reason=f"the label plate is too small to read ({plate.width_px:.0f} px)")
    # Rectify to a frontal plate at ~2x the label texture's aspect (300 x 120), upsampled.
    out_h = 96
    out_w = 240
    flat = _rectify(img, plate.quad, out_w, out_h)
    gray = cv2.cvtColor(flat, cv2.COLOR_RGB2GRAY)
    # White text on blue: threshold the bright glyphs, then draw dark text on white for the recogniser.
    thr, _ = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    glyphs = (gray > thr).astype(np.uint8)
    ys, xs = np.nonzero(glyphs[4:-4, 4:-4])
    if len(xs) < 20:
        return LabelResult(-2, 0.5, reason="a label plate is visible but no characters could be separated")
    glyph_w = float(xs.max() - xs.min() + 1)
    glyph_h = float(ys.max() - ys.min() + 1)
    inv = 255 - gray
    inv = cv2.normalize(inv, None, 0, 255, cv2.NORM_MINMAX)
    pad = cv2.copyMakeBorder(inv, 12, 12, 24, 24, cv2.BORDER_CONSTANT, value=255)
    text, score = recognize(cv2.cvtColor(pad, cv2.COLOR_GRAY2RGB))
    token = best_room_token(text)
    if token is None or score < 0.5:
        return LabelResult(
            -2, round(0.5 * max(score, 0.5), 2), raw=text, reason=f"plate visible, text unreadable ({text!r})"
        )
    expected = _expected_chars(glyph_w, glyph_h)
    # The plate may print more than the label ("Room 12"): compare with the width of all that was
    # read, wide letters wider (a whole "Room 126" is nine digits wide, a "302" of "3027" too short).
    if max(_text_width(token), _text_width(text.strip())) < expected - 1.0:
        return LabelResult(-1, 0.5, raw=text, reason=f"read {token!r} but the plate holds ~{expected:.0f} characters")
    # Conservative calibration: OCR score scaled down, less for small or steeply seen plates.
    size_factor = float(np.clip(plate.width_px / 60.0, 0.6, 1.0))
    conf = min(MAX_CONFIDENCE, 0.95 * score * size_factor)
    return LabelResult(token, round(conf, 2), raw=text, reason="read from the label plate")


def _read_label_generic(img: np.ndarray) -> LabelResult:
    """No label-coloured plate: look for a room-number line anywhere (real-world plates vary)."""
    h, w = img.shape[:2]
    best: tuple[float, str, str] | None = None
    for text, score, box in read_text(img, min_score=0.7):
        token = best_room_token(text)
        if token is None or sum(c.isdigit() for c in token) < 3:
            continue
        xs, ys = box[:, 0], box[:, 1]
        if xs.min() <= 2 or ys.min() <= 2 or xs.max() >= w - 3 or ys.max() >= h - 3:
            continue  # text touching the border may be cut off
        if best is None or score > best[0]:
            best = (score, token, text)
    if best is None:
        return LabelResult(-1, 0.6, reason="no label plate or room number visible")
    return LabelResult(best[1], round(min(MAX_CONFIDENCE, 0.8 * best[0]), 2), raw=best[2], reason="read from text")


# ----------------------------------------------------------------------------------------------
# Directional signs (prompt 3)
# ----------------------------------------------------------------------------------------------

SIGN_KEYS: tuple[str, ...] = ("left", "right", "forward", "backwards")


def sign_border_mask(image: np.ndarray) -> np.ndarray:
    """Pixels of the dark green sign-border colour (robust to shading)."""
    img = image.astype(np.int16)
    r, g, b = img[:, :, 0], img[:, :, 1], img[:, :, 2]
    return ((g >= 30) & (g - r >= 25) & (g - b >= 12) & (g > 1.5 * r)).astype(np.uint8)


@dataclass
class SignRowResult:
    """One sign row as read: arrow direction, text, and confidences."""

    arrow: str
    text: str
    arrow_confidence: float
    text_confidence: float


@dataclass
class SignResult:
    """A sign reading: rows in the prompt-3 dict, plus per-row detail and why it may be empty."""

    rows: dict[str, list[str]]
    detail: list[SignRowResult]
    reason: str = ""


def _empty_sign() -> dict[str, list[str]]:
    return {k: [] for k in SIGN_KEYS}


def find_sign(image: np.ndarray) -> Plate | None:
    """The largest sign plate (outer edge of its green border) in an image, or None."""
    img = _check_image(image, "find_sign")
    h, w = img.shape[:2]
    mask = sign_border_mask(img)
    k = max(3, int(round(min(h, w) / 150)) | 1)
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, cv2.getStructuringElement(cv2.MORPH_RECT, (k, k)))
    # Fill the inside of the border ring so the plate is one solid blob.
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    solid = np.zeros_like(mask)
    cv2.drawContours(solid, contours, -1, 1, thickness=cv2.FILLED)
    plates = _plate_from_mask(solid, min_area=max(200.0, 2e-4 * h * w))
    # A sign is a ring: the inside must be mostly not border-coloured.
    for p in plates:
        inner = solid.astype(bool) & ~mask.astype(bool)
        if inner.sum() > 0.3 * p.area:
            return p
    return None


#: Words common on building signs. Used only to undo the recogniser's look-alike confusions
#: (``l``/``i``/``I``/``1``, ``O``/``0``) in a word that is not otherwise a known word.
SIGN_WORDS: frozenset[str] = frozenset(
    w.lower()
    for w in (
        "Reception Consultation Waiting Public service Services Exam Examination Support Stairs Stairway Elevator "
        "Elevators Lift Lifts Exit Entrance Lobby Office Offices Radiology Pharmacy Laboratory Lab Emergency "
        "Surgery Ward Wards Clinic Toilets Restrooms Cafeteria Patient Patients Admin Administration Imaging "
        "Cardiology Oncology Pediatrics Maternity Outpatients Inpatients Library Lecture Hall Rooms Room Staff "
        "Only Main Info Information Registration Billing Records Theatre Operating Operation Recovery Intensive "
        "Care Unit Wing North South East West Floor Level and to"
    ).split()
)
_LOOKALIKE = {"l": "i", "i": "l", "I": "l", "1": "l", "0": "o", "O": "o"}


def _fix_word(word: str) -> str:
    """Undo look-alike character confusions in one alphabetic word, using :data:`SIGN_WORDS`."""
    core = word.strip(",.;:")
    if not core or not any(c.isalpha() for c in core):
        return word
    if core.lower() in SIGN_WORDS:
        # Known word with stray capitals inside ("WaitIng"): keep only the first letter's case.
        return word.replace(core, core[0] + core[1:].lower()) if not core.isupper() else word
    # Try swapping each look-alike character (one and two swaps) for a known word.
    idx = [i for i, c in enumerate(core) if c in _LOOKALIKE or c.lower() in _LOOKALIKE]
    candidates = []
    for i in idx:
        candidates.append({i})
        candidates += [{i, j} for j in idx if j > i]
    for swap in candidates:
        chars = list(core)
        for i in swap:
            c = chars[i]
            rep = _LOOKALIKE.get(c, _LOOKALIKE.get(c.lower(), c))
            chars[i] = rep.upper() if (i == 0 and core[0].isupper() and rep.isalpha()) else rep
        fixed = "".join(chars)
        if fixed.lower() in SIGN_WORDS:
            return word.replace(core, fixed[0] + fixed[1:].lower())
    # Dropped or misread letters ("Waitng", "cervice"): the closest known word when very close.
    if core.isalpha() and len(core) >= 4:
        close = difflib.get_close_matches(core.lower(), SIGN_WORDS, n=1, cutoff=0.78)
        if close:
            best = close[0]
            best = best.capitalize() if core[0].isupper() else best
            return word.replace(core, best)
    # Several look-alike letters at once ("Publle", "servlec", "Stalts", "Sup0rt"), as small text
    # a few pixels high reads: the known word nearest by a look-alike-weighted edit distance.
    letters = sum(c.isalpha() for c in core)
    if len(core) >= 4 and letters >= len(core) - 2:
        near = _nearest_sign_word(core)
        if near is not None:
            near = near.capitalize() if core[0].isupper() or core[0] in _DIGIT_LOOKS else near
            return word.replace(core, near)
    return word


#: Glyph groups the recogniser confuses on text a few pixels high (thin verticals, round
#: lower-case letters, ...). A substitution inside one group costs :data:`_LOOK_COST`.
_LOOK_GROUPS: tuple[str, ...] = ("il1|!tfj", "ceoa0", "rt", "nmh", "uv", "s5", "bh", "gq9", "z2")
_LOOK_COST, _INDEL_COST = 0.35, 0.7
_DIGIT_LOOKS = "0152"


def _sub_cost(a: str, b: str) -> float:
    if a == b:
        return 0.0
    return _LOOK_COST if any(a in g and b in g for g in _LOOK_GROUPS) else 1.0


def _look_distance(a: str, b: str) -> float:
    """Edit distance from ``a`` to ``b`` where look-alike substitutions are cheap (lower-case inputs)."""
    prev = [j * _INDEL_COST for j in range(len(b) + 1)]
    for i, ca in enumerate(a, 1):
        cur = [i * _INDEL_COST]
        for j, cb in enumerate(b, 1):
            cur.append(min(prev[j] + _INDEL_COST, cur[j - 1] + _INDEL_COST, prev[j - 1] + _sub_cost(ca, cb)))
        prev = cur
    return prev[-1]


def _nearest_sign_word(core: str) -> str | None:
    """The :data:`SIGN_WORDS` entry nearest ``core`` by :func:`_look_distance`, when near and unambiguous.

    Accepted when its cost is at most ``0.2 * len + 0.25`` (about one look-alike per 3 letters,
    or one dropped letter in a 5-letter word) and the runner-up costs at least 0.25 more.
    """
    low = core.lower()
    scored = sorted(
        (_look_distance(low, w), w) for w in SIGN_WORDS if abs(len(w) - len(low)) <= 2 and len(w) >= 4
    )
    if not scored:
        return None
    cost, best = scored[0]
    if cost > 0.2 * len(best) + 0.25:
        return None
    if len(scored) > 1 and scored[1][0] < cost + 0.25:
        return None
    return best


def normalise_sign_text(text: str) -> str:
    """Clean one OCR'd sign row: digit look-alikes in numbers, range dashes, comma spacing, l/i swaps.

    ``"3O17 - 3024 Waiting,Public servlce"`` -> ``"3017-3024 Waiting, Public service"``.
    """
    t = unicodedata.normalize("NFKD", str(text))
    t = "".join(c for c in t if not unicodedata.combining(c) and ord(c) < 128)
    t = " ".join(t.split())
    # A period between words is a misread comma ("Waiting. Public"); decimals are left alone.
    t = re.sub(r"(?<=[A-Za-z])\s*\.\s*(?=[A-Za-z])", ", ", t)
    # Letters that are really digits inside number runs (O -> 0, l/I -> 1).
    t = re.sub(
        r"(?<![A-Za-z])[0-9OolI]{2,6}(?![a-z])",
        lambda m: (
            m.group(0).translate(str.maketrans("OolI", "0011"))
            if sum(c.isdigit() for c in m.group(0)) >= 2
            else m.group(0)
        ),
        t,
    )
    t = re.sub(r"(\d)\s*[-–—~]\s*([A-Za-z]?\d)", r"\1-\2", t)
    t = re.sub(r"^(\d{3,5}) (\d{3,5})\b", r"\1-\2", t)  # a range whose dash was lost
    t = re.sub(r"(\d)([A-Za-z]{3,})", r"\1 \2", t)  # a lost space between a number and a word
    t = re.sub(r"\s*,\s*", ", ", t).strip(", ")
    return " ".join(_fix_word(w) for w in t.split(" "))


#: Digits the recogniser reads for one another on sign text 5-6 px high, where the renderer's
#: nearest-texel sampling drops a stroke (``3024`` read ``3074``, ``3025`` read ``3625``).
_DIGIT_LOOKALIKES: dict[str, str] = {
    "0": "68", "1": "74", "2": "7", "3": "8", "4": "1", "5": "63", "6": "058", "7": "21", "8": "360",
}
_RANGE_RE = re.compile(r"^(\d{2,6})-(\d{2,6})\b")


def _digit_variants(num: str) -> list[str]:
    """``num`` with one digit replaced by a look-alike."""
    return [num[:i] + rep + num[i + 1:] for i, c in enumerate(num) for rep in _DIGIT_LOOKALIKES.get(c, "")]


def _range_fit(ranges: list[tuple[str, str]]) -> tuple[int, int]:
    """(ranges that ascend, ranges that end just before another starts) on one sign."""
    nums = [(int(a), int(b)) for a, b in ranges]
    starts = {lo for lo, _ in nums}
    return sum(lo <= hi for lo, hi in nums), sum(hi + 1 in starts for _, hi in nums)


def _range_span(ranges: list[tuple[str, str]]) -> int:
    return sum(abs(int(b) - int(a)) for a, b in ranges)


def reconcile_sign_ranges(texts: list[str]) -> list[str]:
    """Correct look-alike digits in a sign's room ranges against the sign's other rows.

    A sign's ranges split a floor's rooms between directions: each ascends, and they usually
    meet (``3017-3024`` then ``3025-3041``). A digit misread on text a few pixels high breaks
    that (``3017-3074`` with ``3075-3041``: the second range descends). Readings one or two
    look-alike digits away from what was read are tried; one is taken only when more of the
    sign's ranges then ascend or meet than as read (a pair of changes only when neither change
    alone does as well), and among those the readings with the fewest rooms in all are kept
    (``3075-3641`` ascends too, but spans 566 rooms). A sign whose ranges do not meet, or whose
    reading is already consistent, is left as read; rows without a leading range are untouched.

    Args:
        texts: the rows' normalised texts, in reading order.

    Returns:
        The texts with the corrected ranges.
    """
    idx = [i for i, t in enumerate(texts) if _RANGE_RE.match(t)]
    if len(idx) < 2:
        return list(texts)
    read = [tuple(_RANGE_RE.match(texts[i]).groups()) for i in idx]  # type: ignore[union-attr]
    fit0 = _range_fit(read)

    def changed(rs: list[tuple[str, str]], k: int, end: int, num: str) -> list[tuple[str, str]]:
        out = list(rs)
        out[k] = (num, out[k][1]) if end == 0 else (out[k][0], num)
        return out

    singles = [changed(read, k, e, v) for k in range(len(read)) for e in (0, 1) for v in _digit_variants(read[k][e])]
    best: tuple[tuple[int, int, int, int], list[tuple[str, str]]] | None = None
    for one in singles:
        f1 = _range_fit(one)
        if f1 > fit0:
            key = (*f1, -_range_span(one), -1)
            if best is None or key > best[0]:
                best = (key, one)
        for k in range(len(read)):
            for e in (0, 1):
                if one[k][e] != read[k][e]:
                    continue  # the second change is in another number
                for v in _digit_variants(read[k][e]):
                    two = changed(one, k, e, v)
                    f2 = _range_fit(two)
                    alone = _range_fit(changed(read, k, e, v))
                    if f2 > fit0 and f2 > f1 and f2 > alone:
                        key = (*f2, -_range_span(two), -2)
                        if best is None or key > best[0]:
                            best = (key, two)
    if best is None:
        return list(texts)
    out = list(texts)
    for i, (a, b) in zip(idx, best[1], strict=True):
        out[i] = _RANGE_RE.sub(f"{a}-{b}", out[i], count=1)
    return out


def _row_bands(dark: np.ndarray, min_h: int) -> list[tuple[int, int]]:
    """Horizontal bands of rows holding dark pixels (glyphs), top first."""
    prof = dark.sum(axis=1).astype(float)
    on = prof > max(2.0, 0.01 * dark.shape[1])
    bands = []
    start = None
    for i, v in enumerate(on):
        if v and start is None:
            start = i
        elif not v and start is not None:
            if i - start >= min_h:
                bands.append((start, i))
            start = None
    if start is not None and len(on) - start >= min_h:
        bands.append((start, len(on)))
    return bands


def read_sign(image: np.ndarray) -> SignResult:
    """Read a directional sign: arrow glyph + text per row.

    Args:
        image: HxWx3 uint8 RGB camera image or crop holding the sign.

    Returns:
        The rows grouped by arrow direction (relative to a viewer facing the sign).
    """
    img = _check_image(image, "read_sign")
    plate = find_sign(img)
    if plate is None:
        return SignResult(_empty_sign(), [], reason="no directional sign visible")
    if plate.touches_border and not plate.touches_all:
        return SignResult(_empty_sign(), [], reason="the sign is cut off by the image border")
    if plate.width_px < 60:
        return SignResult(_empty_sign(), [], reason=f"the sign is too small to read ({plate.width_px:.0f} px)")
    # Rectify to the texture's frame: 450 px wide; height from the quad's edges (foreshortening in
    # x is undone by mapping the full width to 450).
    aspect = plate.height_px / max(plate.width_px, 1.0)
    out_w = 450
    out_h = int(np.clip(round(out_w * aspect), 100, 450))
    flat = _rectify(img, plate.quad, out_w, out_h)
    gray = cv2.cvtColor(flat, cv2.COLOR_RGB2GRAY)
    # Inside of the border only (10 px border in texture units, scaled by the height estimate too).
    m = 16
    inner = gray[m:-m, m:-m]
    thr, _ = cv2.threshold(inner, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    dark = (inner < thr).astype(np.uint8)
    if dark.sum() < 30:
        return SignResult(_empty_sign(), [], reason="the sign shows no glyphs")
    bands = _row_bands(dark, min_h=max(4, out_h // 40))
    rows = _empty_sign()
    detail: list[SignRowResult] = []
    for y0, y1 in bands:
        band = dark[y0:y1]
        n, labels, stats, _ = cv2.connectedComponentsWithStats(band, connectivity=8)
        comps = [i for i in range(1, n) if stats[i, cv2.CC_STAT_AREA] >= 12]
        if not comps:
            continue
        # The arrow glyph is the leftmost component in the arrow column (texture x 24..84 -> inner 8..68).
        leftmost = min(comps, key=lambda i: stats[i, cv2.CC_STAT_LEFT])
        ax = stats[leftmost, cv2.CC_STAT_LEFT]
        aw = stats[leftmost, cv2.CC_STAT_WIDTH]
        if ax > 0.25 * inner.shape[1]:
            continue  # no arrow at the left: not a sign row (e.g. a stray mark)
        arrow_mask = (labels == leftmost).astype(np.uint8)
        try:
            arrow, a_conf = classify_arrow(arrow_mask)
        except ArrowError as exc:
            log.debug("sign row %d-%d: arrow not recognised: %s", y0, y1, exc)
            continue
        # Text: the dark pixels right of the arrow, cropped tightly (the recogniser scales the crop
        # to 48 px high, so spare margin would shrink the glyphs).
        right = band.copy()
        right[:, : ax + aw + 2] = 0
        tys, txs = np.nonzero(right)
        if len(txs) < 10:
            text, t_conf = "", 0.0
        else:
            th = int(tys.max() - tys.min() + 1)
            my, mx = max(2, int(0.25 * th)), max(3, int(0.5 * th))
            cy0 = max(0, m + y0 + int(tys.min()) - my)
            cy1 = min(out_h, m + y0 + int(tys.max()) + 1 + my)
            cx0 = max(0, m + int(txs.min()) - mx)
            cx1 = min(out_w, m + int(txs.max()) + 1 + mx)
            crop = cv2.normalize(gray[cy0:cy1, cx0:cx1], None, 0, 255, cv2.NORM_MINMAX)
            text, t_conf = recognize(cv2.cvtColor(crop, cv2.COLOR_GRAY2RGB))
            text = normalise_sign_text(text)
        detail.append(SignRowResult(arrow, text, a_conf, t_conf))
    # One misread digit shows against the sign's other ranges (``3017-3074`` / ``3075-3041``).
    for d, text in zip(detail, reconcile_sign_ranges([d.text for d in detail]), strict=True):
        d.text = text
        if text:
            rows[d.arrow].append(text)
    reason = "read from the sign" if detail else "the sign's rows could not be separated"
    return SignResult(rows, detail, reason=reason)
