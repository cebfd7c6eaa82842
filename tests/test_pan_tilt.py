import math

from py_trees.common import Status

from reasonnav.behaviors.geometry import project
from reasonnav.behaviors.pan_tilt import PanTilt, PanTiltSearch, PointHeadAt
from reasonnav.trees.harness import SimHarness


def test_pan_tilt_point_and_search():
    # Stand in front of door 103 (x 8.5) facing north; its label hangs to the right of the door.
    h = SimHarness("small", start=(8.2, 0.9, 90.0))
    try:
        assert h.run(PanTilt(pan=0.5, tilt=0.2), max_time=3.0) == Status.SUCCESS
        pan, tilt = h.robot.pan_tilt()
        assert abs(pan - 0.5) < 0.05 and abs(tilt - 0.2) < 0.05

        h.run(PanTilt(name="Home"), max_time=3.0)
        h.look(1.5)
        door = h.nearest("door", (8.5, 2.5), 1.0)
        assert door is not None
        search = PanTiltSearch(pattern=[(0.0, 0.1), (-0.45, 0.1), (-0.8, 0.1), (0.45, 0.1)], dwell=0.8)
        assert h.run(search, max_time=20.0, landmark=door.id) == Status.SUCCESS
        label = h.bank.get(h.bb.get("label_id"))
        assert label.category == "room_label"
        assert math.dist(label.xy, door.xy) < 1.6

        point = PointHeadAt(landmark_key="label_id")
        assert h.run(point, max_time=5.0) == Status.SUCCESS
        h.run(PanTilt(name="Hold", pan=h.robot.pan_tilt()[0], tilt=h.robot.pan_tilt()[1]), max_time=0.5)
        frame = h.robot.camera_frame()
        u, v, _ = project(frame, label.position)
        assert abs(u - frame.width / 2) < frame.width * 0.12 and abs(v - frame.height / 2) < frame.height * 0.15

        # Looking only backwards, no label near the door is found: FAILURE with a reason.
        h.run(PanTilt(name="Look back", pan=2.9, tilt=0.0), max_time=4.0, with_stream=False)
        h.stream.reset()
        h.bank.remove(label.id)
        away = PanTiltSearch(name="Search backwards", pattern=[(2.9, 0.0)], dwell=0.5)
        assert h.run(away, max_time=10.0, landmark=door.id) == Status.FAILURE
        assert "room_label" in away.feedback_message
    finally:
        h.close()
