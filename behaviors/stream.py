"""LowLevelStream: perception on each new camera frame + periodic frontier refresh; always RUNNING."""

from __future__ import annotations

from typing import Any

from py_trees.common import Status

from reasonnav.behaviors.base import RobotBehaviour


class LowLevelStream(RobotBehaviour):
    """The low-level stream of the paper (Sec. 3): keep the memory bank up to date.

    Each tick: if the robot has a camera frame newer than the last one processed, run the
    perception stream on it; every ``config.frontier_refresh`` robot seconds, refresh frontiers.
    Never completes (RUNNING); a perception error is logged once per kind and does not stop it.

    Args:
        name: node name.
    """

    NEEDS = ("robot", "bank", "stream")

    def __init__(self, name: str = "LowLevelStream") -> None:
        super().__init__(name=name)
        self.stream: Any = None
        self.frames = 0
        self._last_stamp: float | None = None
        self._last_frontiers = -1e9
        self._errors: set[str] = set()

    def setup(self, **kwargs: Any) -> None:
        """Take the robot, bank and the perception ``stream``."""
        super().setup(**kwargs)
        self.stream = kwargs["stream"]

    def update(self) -> Status:
        """Process the newest frame; refresh frontiers when due."""
        frame = self.robot.camera_frame()
        if frame is not None and frame.stamp != self._last_stamp:
            self._last_stamp = frame.stamp
            try:
                self.stream.process(frame)
                self.frames += 1
            except Exception as exc:  # keep the stream alive; record the problem once per kind
                key = type(exc).__name__
                if key not in self._errors:
                    self._errors.add(key)
                    self.log.write("error", leaf=self.name, error=f"{key}: {exc}")
        now = self.now()
        if now - self._last_frontiers >= self.config.frontier_refresh:
            self._last_frontiers = now
            from reasonnav.behaviors.choose_landmark import refresh_frontiers

            try:
                refresh_frontiers(self.robot, self.bank)
            except Exception as exc:  # a malformed early map must not kill the stream
                if "frontiers" not in self._errors:
                    self._errors.add("frontiers")
                    self.log.write("error", leaf=self.name, error=f"frontiers: {exc}")
        self.feedback_message = f"{self.frames} frames, {len(self.bank.objects())} objects"
        return Status.RUNNING
