import math

from py_trees.common import Status

from reasonnav.behaviors.approach_closer import ApproachCloser
from reasonnav.behaviors.geometry import project
from reasonnav.behaviors.pan_tilt import PanTiltSearch
from reasonnav.trees.harness import SimHarness


def test_approach_closer_stands_in_front_of_the_label_and_looks_at_it():
    # Door 101 (x 3.0): no person nearby, so the straight-in pose is free.
    h = SimHarness("small", start=(2.6, 1.0, 90.0))
    try:
        h.look(1.5)
        door = h.nearest("door", (3.0, 2.5), 1.0)
        assert door is not None
        assert h.run(PanTiltSearch(), max_time=20.0, landmark=door.id) == Status.SUCCESS
        label = h.bank.get(h.bb.get("label_id"))
        leaf = ApproachCloser()
        assert h.run(leaf, max_time=25.0) == Status.SUCCESS
        print(h.runner.ascii())
        pose = h.robot.pose()
        d = math.hypot(pose.x - label.xy[0], pose.y - label.xy[1])
        assert 0.85 <= d <= 1.45, d
        # Facing the label (the label's normal points south, so the robot faces north).
        bearing = math.atan2(label.xy[1] - pose.y, label.xy[0] - pose.x)
        assert math.cos(pose.yaw - bearing) > 0.95
        h.look(0.5)
        frame = h.robot.camera_frame()
        u, v, _ = project(frame, label.position)
        assert abs(u - frame.width / 2) < frame.width * 0.1 and abs(v - frame.height / 2) < frame.height * 0.12

        missing = ApproachCloser(name="Closer to nothing", landmark_key="label_id")
        h.bb.set("label_id", "room_label_999")
        h.bb.set("landmark", "door_999")
        assert h.run(missing, max_time=2.0) == Status.FAILURE
        assert "no plate" in missing.feedback_message
    finally:
        h.close()
