"""PressButton: press the elevator call button or a floor button (the robot's arm / the sim's reach)."""

from __future__ import annotations

from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.base import RobotBehaviour


class PressButton(RobotBehaviour):
    """Press ``target`` (``"call"`` or ``"floor:N"``; ``"floor:{target_floor}"`` is filled in).

    FAILURE when no reachable button was pressed.

    Args:
        name: node name.
        target: button name.
    """

    READS = (keys.TARGET_FLOOR,)

    def __init__(self, name: str = "PressButton", target: str = "call") -> None:
        super().__init__(name=name)
        self.target = target

    def update(self) -> Status:
        """Press once."""
        floor = self.read(keys.TARGET_FLOOR)
        if "{target_floor}" in self.target and floor is None:
            return self.fail("target floor unknown: no floor button to press")
        target = self.target.format(target_floor=floor)
        try:
            ok = bool(self.robot.press(target))
        except ValueError as exc:  # an unknown button name
            return self.fail(str(exc))
        self.log.write("press", button=target, pressed=ok)
        if not ok:
            return self.fail(f"no reachable {target!r} button")
        self.feedback_message = f"pressed {target}"
        return Status.SUCCESS
