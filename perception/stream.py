"""The perception stream: detect -> filter -> track -> memory bank (paper Sec. 3.1).

One :meth:`PerceptionStream.process` call per camera frame. Hidden categories (the "No
Signs/People" ablation) are still detected and tracked; :class:`MemoryBank` leaves them out of
the decision snapshot through ``bank.hidden_categories``.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field

from reasonnav.perception.detector import Detection, Detector
from reasonnav.perception.filters import FilterConfig, Observation, filter_detection
from reasonnav.perception.landmarks import Landmark, MemoryBank
from reasonnav.perception.tracker import Tracker, TrackerConfig
from reasonnav.types import CameraFrame


@dataclass
class PerceptionConfig:
    """Settings of the whole stream.

    Attributes:
        filters: per-label confidence/size filters and geometry settings.
        tracker: matching and confirmation settings.
        labels: detector labels to keep (None: all the detector reports).
    """

    filters: FilterConfig = field(default_factory=FilterConfig)
    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    labels: tuple[str, ...] | None = None


@dataclass
class PerceptionStats:
    """Counters since the stream started.

    Attributes:
        frames: frames processed.
        detections: raw detections per label.
        kept: observations per label that passed the filters.
        rejected: rejected detections per reason (``confidence``, ``width``, ``depth``...).
        landmarks_created: new memory-bank entries per category.
    """

    frames: int = 0
    detections: Counter[str] = field(default_factory=Counter)
    kept: Counter[str] = field(default_factory=Counter)
    rejected: Counter[str] = field(default_factory=Counter)
    landmarks_created: Counter[str] = field(default_factory=Counter)

    def as_dict(self) -> dict[str, object]:
        """Plain-dict copy for logs."""
        return {
            "frames": self.frames,
            "detections": dict(self.detections),
            "kept": dict(self.kept),
            "rejected": dict(self.rejected),
            "landmarks_created": dict(self.landmarks_created),
        }


class PerceptionStream:
    """Runs a detector on frames and keeps a memory bank of confirmed landmarks.

    Args:
        detector: any :class:`~reasonnav.perception.detector.Detector`.
        bank: the memory bank to fill.
        config: stream settings.
        floor_fn: returns the robot's current floor; the frame's ``floor`` when omitted.
    """

    def __init__(
        self,
        detector: Detector,
        bank: MemoryBank,
        config: PerceptionConfig | None = None,
        floor_fn: Callable[[], int] | None = None,
    ) -> None:
        self.detector = detector
        self.bank = bank
        self.config = config or PerceptionConfig()
        self.floor_fn = floor_fn
        self.tracker = Tracker(bank, self.config.tracker)
        self.stats = PerceptionStats()
        self.last_detections: list[Detection] = []
        self.last_observations: list[Observation] = []
        self.last_landmarks: list[Landmark] = []
        self.last_stamp: float | None = None

    def process(self, frame: CameraFrame) -> list[Observation]:
        """Detect, filter and track one frame, updating the memory bank.

        Args:
            frame: the camera frame.

        Returns:
            This frame's observations that passed the filters.
        """
        dets = self.detector.detect(frame)
        if self.config.labels is not None:
            dets = [d for d in dets if d.label in self.config.labels]
        floor = self.floor_fn() if self.floor_fn is not None else frame.floor
        obs: list[Observation] = []
        for d in dets:
            self.stats.detections[d.label] += 1
            o, reason = filter_detection(d, frame, self.config.filters)
            if o is None:
                self.stats.rejected[reason] += 1
                continue
            o.floor = floor
            obs.append(o)
            self.stats.kept[d.label] += 1
        before = {lm.id for lm in self.bank.objects()}
        changed = self.tracker.update(obs, floor=floor)
        for lm in changed:
            if lm.id not in before:
                self.stats.landmarks_created[lm.category] += 1
        self.stats.frames += 1
        self.last_detections = dets
        self.last_observations = obs
        self.last_landmarks = changed
        self.last_stamp = frame.stamp
        return obs

    def detect_only(self, frame: CameraFrame, label: str) -> list[Observation]:
        """Detect and filter one label without touching the tracker (e.g. a skill's room-label search).

        Args:
            frame: the camera frame.
            label: detector label to keep.

        Returns:
            Observations of that label that passed its filter, best confidence first.
        """
        out = []
        for d in self.detector.detect(frame):
            if d.label != label:
                continue
            o, _ = filter_detection(d, frame, self.config.filters)
            if o is not None:
                out.append(o)
        return sorted(out, key=lambda o: -o.confidence)

    def reset(self) -> None:
        """Forget the tracks (call with ``bank.reset()`` on a floor change)."""
        self.tracker.reset()
