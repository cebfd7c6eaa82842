"""ReadSign: read a directional sign and store its rows in global cardinal bins (paper prompt 3)."""

from __future__ import annotations

import math

from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.backend_call import PendingCall
from reasonnav.behaviors.base import RobotBehaviour
from reasonnav.behaviors.geometry import crop_around
from reasonnav.perception.landmarks import empty_directions, yaw_to_cardinal
from reasonnav.vlm.base import BackendError

#: Arrow direction relative to a viewer facing the sign -> angle added to the viewer's heading.
ARROW_OFFSETS: dict[str, float] = {
    "forward": 0.0,
    "left": math.pi / 2.0,
    "backwards": math.pi,
    "right": -math.pi / 2.0,
}


def rows_to_cardinals(rows: dict[str, list[str]], sign_normal: float) -> dict[str, list[str]]:
    """Convert viewer-relative sign rows to global cardinal bins.

    The sign's face points along ``sign_normal``; a reader faces the opposite way, so ``forward``
    (through the sign) is the direction ``sign_normal + pi``, ``left`` is 90 degrees CCW of that.

    Args:
        rows: ``{'left': [...], 'right': [...], 'forward': [...], 'backwards': [...]}``.
        sign_normal: map-frame yaw of the sign's face normal, radians.

    Returns:
        All eight :data:`CARDINALS` keys, each with its texts.
    """
    viewer = sign_normal + math.pi
    out = empty_directions()
    for arrow, texts in rows.items():
        if arrow not in ARROW_OFFSETS:
            raise ValueError(f"sign row direction must be one of {sorted(ARROW_OFFSETS)}, got {arrow!r}")
        out[yaw_to_cardinal(viewer + ARROW_OFFSETS[arrow])].extend(str(t) for t in texts)
    return out


class ReadSign(RobotBehaviour):
    """Read the sign named by ``landmark`` from a full-resolution frame and attach ``directions``.

    The sign's facing is its landmark ``normal``; when unknown, the robot is assumed to face the
    sign squarely (normal = robot yaw + pi).

    Args:
        name: node name.
    """

    READS = (keys.LANDMARK,)
    NEEDS = ("robot", "bank", "backend")

    def __init__(self, name: str = "ReadSign") -> None:
        super().__init__(name=name)
        self._call: PendingCall | None = None
        self._normal = 0.0

    def initialise(self) -> None:
        """Grab a full-resolution frame and start reading."""
        self._call = None
        sign = self.landmark()
        frame = self.robot.camera_frame(full_resolution=True)
        if sign is None or frame is None:
            return
        self._normal = sign.normal if sign.normal is not None else self.robot.pose().yaw + math.pi
        size = sign.size if sign.size[0] > 0 else (0.45, 0.35)
        crop = crop_around(frame, sign.position, size, margin=1.8)
        image = crop if crop is not None else frame.rgb
        self._call = PendingCall(self.backend.read_sign, (image,), self.now(), self.config.decision_latency, self.calls)

    def update(self) -> Status:
        """Poll; convert to cardinals and attach."""
        if self._call is None:
            return self.fail("no sign or no camera frame")
        if not self._call.ready(self.now()):
            return Status.RUNNING
        call, self._call = self._call, None
        try:
            reading = call.result()
        except BackendError as exc:
            return self.fail(f"read_sign failed: {exc}")
        self.log.write("backend_call", leaf=self.name, record=reading.record)
        try:
            directions = rows_to_cardinals(reading.rows, self._normal)
        except ValueError as exc:
            return self.fail(str(exc))
        sign_id = self.read(keys.LANDMARK)
        self.bank.attach(sign_id, directions=directions, rows=reading.rows)
        self.log.write("attach", landmark=sign_id, directions=directions, rows=reading.rows)
        if not any(directions.values()):
            return self.fail("sign read but no text found")
        self.feedback_message = ", ".join(f"{k}: {v}" for k, v in directions.items() if v)
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        """Interrupted: stop waiting."""
        if new_status == Status.INVALID and self._call is not None:
            self._call.abandon()
        self._call = None
