"""OpenCV's HOG people detector as a :class:`~reasonnav.perception.detector.Detector`.

Uses the linear SVM that ships inside OpenCV (``cv2.HOGDescriptor_getDefaultPeopleDetector``,
Dalal-Triggs pedestrians), so it needs no weights file. It finds upright, mostly full-body people
at 64x128 px and larger. OpenCV 5 moved HOG out of the main package; with OpenCV 5 this raises
:class:`DetectorUnavailable` (install ``opencv-python-headless<5`` or the contrib build).
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from reasonnav.perception.detector import PERSON_LABEL, Detection, DetectorUnavailable, check_frame
from reasonnav.types import CameraFrame


def _hog_class() -> type:
    for mod in (cv2, getattr(cv2, "xobjdetect", None)):
        cls = getattr(mod, "HOGDescriptor", None) if mod is not None else None
        if cls is not None:
            return cls
    raise DetectorUnavailable(
        f"OpenCV {cv2.__version__} has no HOGDescriptor (OpenCV 5 moved it out of the main package); "
        "install opencv-python-headless<5 or opencv-contrib-python-headless to use the HOG person detector"
    )


def _default_people_svm() -> np.ndarray:
    for mod in (cv2, getattr(cv2, "xobjdetect", None)):
        fn = getattr(mod, "HOGDescriptor_getDefaultPeopleDetector", None) if mod is not None else None
        if fn is not None:
            return fn()
    cls = _hog_class()
    return cls.getDefaultPeopleDetector()


def nms(boxes: np.ndarray, scores: np.ndarray, iou: float = 0.4) -> list[int]:
    """Greedy non-maximum suppression.

    Args:
        boxes: (N, 4) as (u0, v0, u1, v1) pixels.
        scores: (N,) scores.
        iou: overlap above which the lower-scored box is dropped.

    Returns:
        Indices kept, best first.
    """
    order = list(np.argsort(-scores))
    keep: list[int] = []
    while order:
        i = order.pop(0)
        keep.append(int(i))
        rest = []
        for j in order:
            ix0, iy0 = max(boxes[i, 0], boxes[j, 0]), max(boxes[i, 1], boxes[j, 1])
            ix1, iy1 = min(boxes[i, 2], boxes[j, 2]), min(boxes[i, 3], boxes[j, 3])
            inter = max(0.0, ix1 - ix0) * max(0.0, iy1 - iy0)
            a = (boxes[i, 2] - boxes[i, 0]) * (boxes[i, 3] - boxes[i, 1])
            b = (boxes[j, 2] - boxes[j, 0]) * (boxes[j, 3] - boxes[j, 1])
            if inter / max(a + b - inter, 1e-9) <= iou:
                rest.append(j)
        order = rest
    return keep


class HogPersonDetector:
    """Person detector on HOG features with OpenCV's default people SVM.

    The defaults are tuned on rendered simulator people (``reasonnav.sim.world.person_parts``) in the
    robot's 320x240 stream and its 960x720 full-resolution frame: the image is resized to 480 rows
    (people at 3-5 m become taller than the SVM's 96 px person), padded by a fifth of its height (a
    person at 2-3 m whose feet touch the frame edge, or who is too tall for a window with its margin, is
    still found), windows with an SVM margin above -1 are grouped by OpenCV and a group is reported when
    its margin exceeds 0.3 (below that, door frames fire). Measured recall and false positives are in
    ``tests/test_hog.py``.

    Args:
        hit_threshold: SVM margin a window must exceed before OpenCV groups windows (``hitThreshold``);
            below zero lets more windows vote for a group.
        win_stride: sliding-window step, pixels (of the resized image).
        scale: pyramid scale step.
        upscale: resize the image by this factor first; ignored when ``work_height`` is set.
        work_height: resize the image to this many rows first (None: use ``upscale``).
        pad: grow the image by this fraction of its height on every side (edge pixels repeated) before
            detecting, so a person cut by the frame edge, or too tall for a 64x128 window with its margin
            (a person fills 96 of its 128 rows), can still be found; boxes are clipped to the frame.
        min_score: SVM margin a grouped detection must reach to be reported.
        score_scale: SVM margin that maps to confidence 0.73 (logistic squashing to [0, 1]).
        iou: non-maximum suppression overlap.

    Raises:
        DetectorUnavailable: the installed OpenCV has no HOG module.
        ValueError: a parameter out of range.
    """

    labels: tuple[str, ...] = (PERSON_LABEL,)

    def __init__(self, hit_threshold: float = -1.0, win_stride: int = 8, scale: float = 1.05, upscale: float = 1.0,
                 score_scale: float = 1.0, iou: float = 0.4, pad: float = 0.2, work_height: int | None = 480,
                 min_score: float = 0.3) -> None:
        bad_height = work_height is not None and work_height < 128
        if upscale <= 0 or scale <= 1.0 or win_stride <= 0 or pad < 0 or bad_height:
            raise ValueError(f"HogPersonDetector: need upscale > 0, scale > 1, win_stride > 0, pad >= 0, "
                             f"work_height None or >= 128 (got {upscale}, {scale}, {win_stride}, {pad}, {work_height})")
        self._hog = _hog_class()()
        self._hog.setSVMDetector(_default_people_svm())
        self.hit_threshold = hit_threshold
        self.win_stride = win_stride
        self.scale = scale
        self.upscale = upscale
        self.work_height = work_height
        self.pad = pad
        self.min_score = min_score
        self.score_scale = score_scale
        self.iou = iou

    def detect_image(self, rgb: np.ndarray) -> list[Detection]:
        """Detect people in an HxWx3 uint8 RGB image."""
        if rgb.ndim != 3 or rgb.shape[2] != 3:
            raise ValueError(f"HogPersonDetector: need an HxWx3 image, got shape {rgb.shape}")
        img = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2GRAY)
        factor = self.upscale if self.work_height is None else self.work_height / img.shape[0]
        if factor != 1.0:
            img = cv2.resize(img, None, fx=factor, fy=factor,
                             interpolation=cv2.INTER_LINEAR if factor > 1.0 else cv2.INTER_AREA)
        pad = int(round(self.pad * img.shape[0]))
        if pad > 0:
            img = cv2.copyMakeBorder(img, pad, pad, pad, pad, cv2.BORDER_REPLICATE)
        rects, weights = self._hog.detectMultiScale(
            img, hitThreshold=self.hit_threshold, winStride=(self.win_stride, self.win_stride), padding=(8, 8),
            scale=self.scale,
        )
        if len(rects) == 0:
            return []
        rects = np.asarray(rects, dtype=float).reshape(-1, 4)
        rects[:, :2] -= pad
        rects /= factor
        scores = np.asarray(weights, dtype=float).reshape(-1)
        keep = scores >= self.min_score
        rects, scores = rects[keep], scores[keep]
        if len(scores) == 0:
            return []
        boxes = np.stack([rects[:, 0], rects[:, 1], rects[:, 0] + rects[:, 2], rects[:, 1] + rects[:, 3]], axis=1)
        h, w = rgb.shape[:2]
        boxes[:, [0, 2]] = boxes[:, [0, 2]].clip(0, w)
        boxes[:, [1, 3]] = boxes[:, [1, 3]].clip(0, h)
        out = []
        for i in nms(boxes, scores, self.iou):
            b = boxes[i]
            if b[2] - b[0] < 2 or b[3] - b[1] < 2:
                continue
            conf = 1.0 / (1.0 + math.exp(-float(scores[i]) / max(self.score_scale, 1e-9)))
            out.append(Detection(PERSON_LABEL, (float(b[0]), float(b[1]), float(b[2]), float(b[3])), conf))
        return out

    def detect(self, frame: CameraFrame) -> list[Detection]:
        """Detect people in a camera frame."""
        check_frame(frame)
        return self.detect_image(frame.rgb)
