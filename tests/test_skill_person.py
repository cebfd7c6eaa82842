import py_trees
from py_trees.common import Status

from reasonnav.perception.landmarks import CARDINALS
from reasonnav.skills.person import create_person_subtree
from reasonnav.trees.harness import SimHarness


def test_person_subtree_directions_note_and_directory_answer():
    h = SimHarness("small", start=(6.0, 1.2, 0.0), goal="101")
    try:
        h.look(1.5)
        nurse = h.nearest("person", (9.0, 1.2), 1.0)
        assert nurse is not None
        tree = create_person_subtree(h.config)
        assert h.run(tree, max_time=60.0, landmark=nurse.id) == Status.SUCCESS
        print(py_trees.display.unicode_tree(tree, show_status=True))
        # Asked from person_standoff (1.1 m), well inside the 2.5 m people answer from: from 2 m,
        # people who wander drifted out of it (docs/benchmark.md, "Issue 17, ninth pass").
        gap = h.robot.pose().distance_to(h.bank.get(nurse.id).xy)
        assert abs(gap - h.config.person_standoff) <= 0.5, gap
        asked = [d["text"] for d in h.robot.dialogue if d["speaker"] == "robot"]
        assert "Hi, I am a delivery robot! Do you know where Room 101 is?" in asked
        note = h.bank.get(nurse.id).info["note"]
        print(h.bb.get("conversation"), "->", note)
        # 101 is at the west end; the note is in cardinal directions, not left/right.
        assert "West" in note and any(c in note for c in CARDINALS)

        # A staff name: the directory question, and the answer updates the goal room.
        h.set_goal("Dr. Lee")
        h.bank.get(nurse.id).info.clear()
        tree = create_person_subtree(h.config)
        assert h.run(tree, max_time=60.0, landmark=nurse.id) == Status.SUCCESS
        asked = [d["text"] for d in h.robot.dialogue if d["speaker"] == "robot"]
        assert asked[-1] == "Hi, I am a delivery robot! Do you know which room # Dr. Lee is in?"
        assert h.bb.get("goal_room") == "103"
        assert h.log.of_kind("goal_update")[-1]["goal_room"] == "103"
    finally:
        h.close()


def test_people_are_asked_from_well_inside_the_range_they_answer_from():
    # The simulated people answer only within address_range (2.5 m) in front of the robot, and in
    # the paper preset they wander at up to 0.24 m/s. A 2 m stand-off left them out of it: 7
    # unanswered asks in the 14 paper-preset hospital episodes against 4, SPL 0.613 -> 0.538
    # (docs/benchmark.md, "Issue 17, ninth pass"). Keep a metre of margin.
    from reasonnav.sim.robot import SimConfig
    from reasonnav.trees.config import TreeConfig

    cfg = TreeConfig()
    assert cfg.person_standoff + cfg.approach_tolerance <= SimConfig().address_range - 1.0
