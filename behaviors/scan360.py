"""Scan360: turn a full circle in place while the low-level stream keeps detecting (paper: frontier skill)."""

from __future__ import annotations

import math

from py_trees.common import Status

from reasonnav.behaviors.base import RobotBehaviour
from reasonnav.types import NavState, wrap_angle


class Scan360(RobotBehaviour):
    """Look all around: rotate the base in ``steps`` turns (or pan the head), dwelling after each.

    The detection stream runs in parallel (root Parallel), so everything seen while turning
    reaches the memory bank. FAILURE only if the base refuses to turn (head mode never fails).

    Args:
        name: node name.
        steps: number of equal turns making 360 degrees.
        dwell: robot seconds to hold still after each turn (tracker confirmation).
        mode: ``"base"`` rotates the base; ``"head"`` sweeps the pan joint across its range.
    """

    def __init__(self, name: str = "Scan360", steps: int = 4, dwell: float = 0.5, mode: str = "base") -> None:
        super().__init__(name=name)
        if mode not in ("base", "head"):
            raise ValueError(f"Scan360 mode must be 'base' or 'head', got {mode!r}")
        self.steps = max(1, steps)
        self.dwell = dwell
        self.mode = mode
        self._step = 0
        self._phase = "turn"
        self._t0 = 0.0
        self._sent = False
        self._yaw0 = 0.0

    def initialise(self) -> None:
        """Start the first turn."""
        self._step = 0
        self._yaw0 = self.robot.pose().yaw
        self._start_turn()

    def _start_turn(self) -> None:
        self._phase = "turn"
        if self.mode == "base":
            # Turn to the absolute heading of this step, so per-turn shortfalls do not accumulate.
            step = 2.0 * math.pi / self.steps
            target = self._yaw0 + (self._step + 1) * step
            delta = wrap_angle(target - self.robot.pose().yaw)
            if delta < 0.25 * step:
                delta += 2.0 * math.pi
            self.robot.rotate(delta)
            self._sent = True
        else:
            pan = -math.pi + (self._step + 0.5) * 2.0 * math.pi / self.steps
            self.robot.set_pan_tilt(pan, 0.0)

    def update(self) -> Status:
        """Advance turn -> dwell -> next turn; SUCCESS after the last dwell."""
        if self._phase == "turn":
            if self.mode == "base":
                st = self.robot.navigation_status()
                if st.state in (NavState.FAILED, NavState.CANCELED):
                    self._sent = False
                    return self.fail(f"turn {self._step + 1}/{self.steps} failed: {st.reason or st.state.value}")
                if st.state != NavState.SUCCEEDED:
                    return Status.RUNNING
                self._sent = False
            elif not self.robot.pan_tilt_reached(0.05):
                return Status.RUNNING
            self._phase = "dwell"
            self._t0 = self.now()
        if self.now() - self._t0 < self.dwell:
            return Status.RUNNING
        self._step += 1
        self.feedback_message = f"{self._step}/{self.steps}"
        if self._step >= self.steps:
            if self.mode == "head":
                self.robot.set_pan_tilt(0.0, 0.0)
            return Status.SUCCESS
        self._start_turn()
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        """Interrupted: stop the turn."""
        if new_status == Status.INVALID and self._sent and self.robot is not None:
            self.robot.cancel()
        self._sent = False
