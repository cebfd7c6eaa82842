"""Detection dataclass and Detector protocol."""

from __future__ import annotations

import numpy as np
import pytest

from reasonnav.perception.detector import LABELS, Detection, DetectionError, Detector, check_frame
from reasonnav.perception.landmarks import DETECTOR_LABELS
from reasonnav.perception.sim_detector import SimDetector
from reasonnav.types import CameraFrame


def test_labels_map_to_categories() -> None:
    assert LABELS == ("door", "person", "directions sign", "room label", "elevator", "button panel")
    assert all(lab in DETECTOR_LABELS for lab in LABELS)


def test_detection_fields() -> None:
    d = Detection("door", (1, 2, 11, 22), 0.5)
    assert d.center == (6.0, 12.0) and d.width_px == 10 and d.height_px == 20 and d.source_id is None
    with pytest.raises(DetectionError, match="box"):
        Detection("door", (0, 0, float("nan"), 1), 0.5)
    with pytest.raises(DetectionError, match="mask"):
        Detection("door", (0, 0, 1, 1), 0.5, mask=np.zeros((2, 2), np.uint8))


def test_protocol_and_frame_checks() -> None:
    assert isinstance(SimDetector({}), Detector)
    f = CameraFrame(np.zeros((4, 4, 3), np.uint8), np.zeros((4, 5), np.float32), (1, 1, 2, 2), np.eye(4), 0.0)
    with pytest.raises(DetectionError, match="depth shape"):
        check_frame(f)
