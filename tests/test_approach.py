import math

import py_trees
from py_trees.common import Status

from reasonnav.behaviors.approach import Approach
from reasonnav.behaviors.wait_for import WaitFor
from reasonnav.trees.harness import SimHarness
from reasonnav.types import NavState


def test_approach_door_then_unknown_then_interrupted():
    h = SimHarness("small", start=(6.0, 1.2, 0.0))
    try:
        h.look(1.5)
        door = h.nearest("door", (8.5, 2.5), 1.0)
        assert door is not None, [lm.id for lm in h.bank.objects()]
        leaf = Approach(standoff=1.2)
        status = h.run(leaf, max_time=30.0, landmark=door.id)
        print(h.runner.ascii())
        assert status == Status.SUCCESS
        pose = h.robot.pose()
        # 1.2 m in front of the door (its normal points south into the corridor), or at one of the
        # leaf's shifted candidates when its own map shows the first one blocked, facing the door.
        front = (door.xy[0], door.xy[1] - 1.2)
        spots = [front, (front[0] - 0.6, front[1]), (front[0] + 0.6, front[1]), (front[0], front[1] - 0.5)]
        assert min(math.hypot(pose.x - x, pose.y - y) for x, y in spots) < 0.45, (pose, spots)
        assert math.cos(pose.yaw - math.atan2(door.xy[1] - pose.y, door.xy[0] - pose.x)) > 0.9

        missing = Approach(name="Approach missing")
        assert h.run(missing, max_time=2.0, landmark="door_999") == Status.FAILURE
        assert "no landmark" in missing.feedback_message

        # Interrupted by a higher priority (the Parallel's other child succeeds): the goal is cancelled.
        interrupted = Approach(name="Approach interrupted", standoff=2.8)
        par = py_trees.composites.Parallel(
            name="Interrupt", policy=py_trees.common.ParallelPolicy.SuccessOnOne(),
            children=[WaitFor(name="Higher priority", duration=1.0), interrupted],
        )
        h.bb.set("landmark", door.id)
        h.run(par, max_time=5.0, with_stream=False)
        print(py_trees.display.unicode_tree(par, show_status=True))
        assert interrupted.status == Status.INVALID
        assert h.robot.navigation_status().state == NavState.CANCELED
        assert h.log.of_kind("nav_cancelled")
    finally:
        h.close()


def test_a_door_seen_from_inside_its_room_is_approached_from_free_space_the_robot_has_seen():
    # The hospital's room 3041: standing inside it facing west, the robot sees the open door leaf at
    # x = 87.8 m, whose normal points east, toward the camera; 2.1 m along it lies behind the
    # room's east wall (x = 89.0 m) in space nobody has mapped (an episode once spent 360 s
    # trying to get there). The leaf moves the pose closer, into the room, and logs why.
    h = SimHarness("hospital", start=(88.6, 25.2, 180.0, 3))
    try:
        h.look(5.0)
        door = h.nearest("door", (87.8, 25.2), 1.0)
        assert door is not None and door.normal is not None and math.cos(door.normal) > 0.9, door
        leaf = Approach(standoff=2.1)
        assert h.run(leaf, max_time=30.0, landmark=door.id) == Status.SUCCESS, leaf.feedback_message
        moved = h.log.of_kind("approach_moved")
        assert len(moved) == 1 and moved[0]["planned"]["x"] > 89.0, moved
        assert leaf.goal is not None and door.xy[0] + 0.55 < leaf.goal.x < 89.0 - 0.35, leaf.goal
        assert math.cos(leaf.goal.yaw - math.pi) > 0.99
    finally:
        h.close()
