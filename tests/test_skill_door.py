import math

import py_trees
from py_trees.common import Status

from reasonnav.skills.door import create_door_subtree
from reasonnav.trees.harness import SimHarness


def _room_at(plan, xy):
    """The room whose door centre is nearest ``xy`` (ground truth from the floor plan)."""
    best = None
    for room in plan.floors[0].rooms:
        x0, y0, x1, y1 = room.rect
        d = room.door
        cx = x0 + d.offset if d.wall in ("north", "south") else (x0 if d.wall == "west" else x1)
        cy = y0 + d.offset if d.wall in ("east", "west") else (y0 if d.wall == "south" else y1)
        dist = math.hypot(cx - xy[0], cy - xy[1])
        if best is None or dist < best[0]:
            best = (dist, room.number)
    return best[1]


def test_door_subtree_reads_the_label_from_pixels_and_ends_on_goal():
    # Door 103 is next to the nurse: the straight-in reading pose is blocked, the retry shifts it.
    h = SimHarness("small", start=(8.0, 1.0, 90.0), goal="103")
    try:
        h.look(1.5)
        door = h.nearest("door", (8.5, 2.5), 1.0)
        assert door is not None
        tree = create_door_subtree(h.config)
        assert h.run(tree, max_time=60.0, landmark=door.id) == Status.SUCCESS
        print(py_trees.display.unicode_tree(tree, show_status=True))
        label = h.bank.get(door.id).info["label"]
        assert label == _room_at(h.plan, door.xy) == "103"
        assert h.bb.get("goal_reached") is True
        assert h.bank.get(door.id).json_name() == "a door"  # visited is the loop's job (MarkVisited)
    finally:
        h.close()
