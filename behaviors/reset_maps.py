"""ResetMaps: on a new floor, forget the landmarks and the map (paper: SLAM and landmark maps reset)."""

from __future__ import annotations

from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.base import RobotBehaviour


class ResetMaps(RobotBehaviour):
    """Clear the memory bank, reset the robot's mapper (``reset_map()`` if it has one), record the floor.

    Args:
        name: node name.
    """

    WRITES = (keys.FLOOR,)
    READS = (keys.TARGET_FLOOR,)
    NEEDS = ("robot", "bank")

    def __init__(self, name: str = "ResetMaps") -> None:
        super().__init__(name=name)
        self.stream: object = None

    def setup(self, **kwargs: object) -> None:
        """Also take the perception ``stream`` (its tracks are reset with the bank)."""
        super().setup(**kwargs)
        self.stream = kwargs.get("stream")

    def update(self) -> Status:
        """Reset and record."""
        old = self.read(keys.FLOOR)
        hidden = set(self.bank.hidden_categories)
        self.bank.reset()
        self.bank.hidden_categories = hidden
        if self.stream is not None and hasattr(self.stream, "reset"):
            self.stream.reset()
        reset = getattr(self.robot, "reset_map", None)
        if callable(reset):
            reset()
        floor = int(self.robot.floor())
        self.bb.set(keys.FLOOR, floor)
        self.log.write("floor_change", old=old, new=floor, mapper_reset=callable(reset))
        self.feedback_message = f"floor {floor}"
        return Status.SUCCESS
