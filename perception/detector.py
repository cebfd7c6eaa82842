"""Detections and the detector interface (paper Sec. 3.1, appendix "Object Detection Details").

A detector turns one :class:`~reasonnav.types.CameraFrame` into labelled image boxes. The
paper queries NanoOWL with text labels; we ship three detectors behind one protocol: the
simulator's segmentation-based :class:`~reasonnav.perception.sim_detector.SimDetector`, OpenCV's
HOG people detector (:mod:`reasonnav.perception.hog`) and an OWL-ViT / OWLv2 adapter
(:mod:`reasonnav.perception.owl`) for users who have the weights locally.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from reasonnav.types import CameraFrame

DOOR_LABEL = "door"
PERSON_LABEL = "person"
SIGN_LABEL = "directions sign"
ROOM_LABEL_LABEL = "room label"
ELEVATOR_LABEL = "elevator"
BUTTON_PANEL_LABEL = "button panel"

#: The detector's text labels: the paper's three queries, the door skill's ``room label`` query and
#: the elevator extension's two (appendix "Extension to Multi-Floor Scenarios").
LABELS: tuple[str, ...] = (
    DOOR_LABEL,
    PERSON_LABEL,
    SIGN_LABEL,
    ROOM_LABEL_LABEL,
    ELEVATOR_LABEL,
    BUTTON_PANEL_LABEL,
)


class DetectorUnavailable(RuntimeError):
    """A detector cannot run here (a missing optional package, model weights or OpenCV module)."""


class DetectionError(ValueError):
    """A detection or frame that cannot be used (bad box, wrong image shapes...)."""


@dataclass
class Detection:
    """One labelled box in an image.

    Attributes:
        label: detector text label, one of :data:`LABELS`.
        box: (u0, v0, u1, v1) pixels, u0 < u1 and v0 < v1 (columns then rows; exclusive max).
        confidence: detector score in [0, 1] (OWL-like scale: small for labels and signs).
        source_id: simulator only: the body id the box came from, for evaluation. The tracker
            never uses it.
        mask: optional HxW bool array, the object's pixels in the same frame (instance mask).
    """

    label: str
    box: tuple[float, float, float, float]
    confidence: float
    source_id: int | None = None
    mask: np.ndarray | None = None

    def __post_init__(self) -> None:
        u0, v0, u1, v1 = (float(b) for b in self.box)
        if not (np.isfinite([u0, v0, u1, v1]).all() and u1 > u0 and v1 > v0):
            raise DetectionError(
                f"detection {self.label!r}: box must be finite with u0 < u1 and v0 < v1, got {self.box}"
            )
        self.box = (u0, v0, u1, v1)
        self.confidence = float(self.confidence)
        if self.mask is not None and (self.mask.ndim != 2 or self.mask.dtype != bool):
            raise DetectionError(f"detection {self.label!r}: mask must be a 2D bool array, got {self.mask.dtype} "
                                 f"with shape {self.mask.shape}")

    @property
    def center(self) -> tuple[float, float]:
        """Box centre (u, v), pixels."""
        u0, v0, u1, v1 = self.box
        return ((u0 + u1) / 2.0, (v0 + v1) / 2.0)

    @property
    def width_px(self) -> float:
        """Box width, pixels."""
        return self.box[2] - self.box[0]

    @property
    def height_px(self) -> float:
        """Box height, pixels."""
        return self.box[3] - self.box[1]


@runtime_checkable
class Detector(Protocol):
    """Anything that turns a camera frame into detections."""

    labels: tuple[str, ...]

    def detect(self, frame: CameraFrame) -> list[Detection]:
        """Detect objects of :attr:`labels` in one frame."""
        ...


def check_frame(frame: CameraFrame, need_segmentation: bool = False) -> None:
    """Raise :class:`DetectionError` when a frame's images do not fit together.

    Args:
        frame: the frame.
        need_segmentation: whether a segmentation image is required (simulator detector).
    """
    if frame.rgb.ndim != 3 or frame.rgb.shape[2] != 3:
        raise DetectionError(f"frame rgb must be HxWx3, got shape {frame.rgb.shape}")
    if frame.depth.shape != frame.rgb.shape[:2]:
        raise DetectionError(f"frame depth shape {frame.depth.shape} does not match rgb {frame.rgb.shape[:2]}")
    if need_segmentation:
        if frame.segmentation is None:
            raise DetectionError("this detector needs the renderer's segmentation image; the frame has none")
        if frame.segmentation.shape != frame.rgb.shape[:2]:
            raise DetectionError(
                f"frame segmentation shape {frame.segmentation.shape} does not match rgb {frame.rgb.shape[:2]}"
            )
