"""WaitDoorOpen: watch the centre depth of the camera frame until the elevator door opens (or closes)."""

from __future__ import annotations

import numpy as np
from py_trees.common import Status

from reasonnav.behaviors.base import RobotBehaviour
from reasonnav.types import CameraFrame


def centre_depth(frame: CameraFrame, width: float = 0.4, height: float = 0.1, percentile: float = 20.0) -> float:
    """Depth (metres) of a central band of the image: its ``percentile`` (low: most of it must be far).

    A band ``width`` x ``height`` (fractions of the image) catches a door only once it is open
    wide enough to drive through, not when the first crack appears. inf counts as far.
    """
    h, w = frame.depth.shape
    dh, dw = max(1, int(h * height / 2)), max(1, int(w * width / 2))
    win = frame.depth[h // 2 - dh : h // 2 + dh, w // 2 - dw : w // 2 + dw]
    vals = np.where(np.isfinite(win), win, 1e3)
    return float(np.percentile(vals, percentile))


class WaitDoorOpen(RobotBehaviour):
    """RUNNING until the centre depth is above (``open=True``) or below the threshold.

    Paper (multi-floor appendix): "uses the center depth values from the pan-tilt camera to sense
    when the elevator door has opened based on a threshold". Needs ``frames`` consecutive fresh
    frames agreeing, so a person walking past does not count. Bound it with ClockTimeout.

    Args:
        name: node name.
        open: wait for open (True) or closed (False).
        threshold: metres (None: config.door_open_depth).
        frames: consecutive agreeing frames.
        band: width of the central band watched, as a fraction of the image width (point the
            head at the door first; a door seen at an angle fills less of the image).
    """

    def __init__(self, name: str = "WaitDoorOpen", open: bool = True, threshold: float | None = None,
                 frames: int = 3, band: float = 0.25) -> None:
        super().__init__(name=name)
        self.band = band
        self.open = open
        self.threshold = threshold
        self.frames = frames
        self._count = 0
        self._last_stamp: float | None = None
        self.depth = float("nan")

    def initialise(self) -> None:
        """Reset the agreement counter."""
        self._count = 0
        self._last_stamp = None

    def update(self) -> Status:
        """Check the newest frame."""
        frame = self.robot.camera_frame()
        if frame is None or frame.stamp == self._last_stamp:
            return Status.RUNNING
        self._last_stamp = frame.stamp
        thr = self.threshold if self.threshold is not None else float(self.config.door_open_depth)
        self.depth = centre_depth(frame, width=self.band)
        is_open = self.depth > thr
        self._count = self._count + 1 if is_open == self.open else 0
        self.feedback_message = f"centre depth {self.depth:.2f} m ({'open' if is_open else 'closed'})"
        return Status.SUCCESS if self._count >= self.frames else Status.RUNNING
