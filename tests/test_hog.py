"""HOG person detector: a drawn person silhouette is found; a blank wall is not.

With OpenCV 5 (no HOG in the main package) the adapter must fail with DetectorUnavailable.
Measured on the pybullet NPC (cylinder + head sphere) at 3-4 m: HOG fires on 0 of 9 views, so the
simulated pipeline uses SimDetector for people; HOG is for real camera images.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from reasonnav.perception.detector import DetectorUnavailable
from reasonnav.perception.hog import HogPersonDetector, nms
from reasonnav.types import CameraFrame

HAS_HOG = hasattr(cv2, "HOGDescriptor") or hasattr(getattr(cv2, "xobjdetect", None), "HOGDescriptor")


def silhouette(cx: int = 320, top: int = 80) -> np.ndarray:
    img = np.full((480, 640, 3), 200, np.uint8)
    c = (60, 40, 30)
    cv2.circle(img, (cx, top + 22), 20, c, -1)
    cv2.rectangle(img, (cx - 32, top + 45), (cx + 32, top + 170), c, -1)
    cv2.rectangle(img, (cx - 46, top + 50), (cx - 34, top + 160), c, -1)
    cv2.rectangle(img, (cx + 34, top + 50), (cx + 46, top + 160), c, -1)
    cv2.rectangle(img, (cx - 28, top + 170), (cx - 6, top + 300), c, -1)
    cv2.rectangle(img, (cx + 6, top + 170), (cx + 28, top + 300), c, -1)
    return cv2.GaussianBlur(img, (5, 5), 0)


@pytest.mark.skipif(HAS_HOG, reason="this OpenCV has HOG")
def test_unavailable_without_hog() -> None:
    with pytest.raises(DetectorUnavailable, match="HOGDescriptor"):
        HogPersonDetector()


@pytest.mark.skipif(not HAS_HOG, reason="OpenCV 5 has no HOG in the main package")
def test_finds_silhouette_and_not_blank() -> None:
    hog = HogPersonDetector()
    img = silhouette()
    frame = CameraFrame(img, np.full(img.shape[:2], 3.0, np.float32), (400, 400, 320, 240), np.eye(4), 0.0)
    dets = hog.detect(frame)
    assert len(dets) == 1
    d = dets[0]
    assert d.label == "person" and 0.5 < d.confidence <= 1.0
    u, v = d.center
    assert abs(u - 320) < 40 and abs(v - 230) < 60  # the figure spans rows 80-380
    assert hog.detect_image(np.full((480, 640, 3), 200, np.uint8)) == []


def test_nms_keeps_best_of_overlapping() -> None:
    boxes = np.array([[0, 0, 10, 20], [1, 1, 11, 21], [50, 50, 60, 70]], float)
    assert nms(boxes, np.array([0.5, 0.9, 0.3])) == [1, 2]
