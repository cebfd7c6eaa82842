"""Runs the docs/skills.md example: an "information desk" category added in one file."""

import math

import py_trees
import pytest
from py_trees.common import Status

from reasonnav.behaviors.listen import Listen
from reasonnav.behaviors.speak import Speak
from reasonnav.behaviors.write_note import WriteNote
from reasonnav.perception import landmarks
from reasonnav.perception.landmarks import Landmark
from reasonnav.skills.common import approach_with_recovery
from reasonnav.skills.registry import (
    SkillRegistryError,
    get_skill,
    register_skill,
    registered_skills,
    unregister_skill,
)
from reasonnav.trees.config import TreeConfig
from reasonnav.trees.harness import SimHarness
from reasonnav.trees.root import create_root

QUESTION = "Hi, I am a delivery robot! Do you know where Room {room} is?"


def create_information_desk_subtree(config) -> py_trees.behaviour.Behaviour:
    return py_trees.composites.Sequence(
        name="Information desk skill",
        memory=True,
        children=[
            approach_with_recovery(config, standoff=config.person_standoff, name="Approach desk"),
            Speak(name="Ask the desk", text=QUESTION, text_key=None),
            Listen(),
            WriteNote(),
        ],
    )


@pytest.fixture
def desk_skill():
    spec = register_skill("information_desk", detector_label="information desk", json_name="an information desk",
                          factory=create_information_desk_subtree,
                          prompt_hint="an information desk: staff there know where every room is")
    yield spec
    unregister_skill("information_desk")


def test_builtin_skills_and_bad_registrations():
    cats = [s.category for s in registered_skills()]
    assert cats[:5] == ["frontier", "door", "sign", "person", "elevator"]
    assert get_skill("door").json_name == "a door"
    with pytest.raises(SkillRegistryError, match="already registered"):
        register_skill("door", "door", "a door", create_information_desk_subtree)
    with pytest.raises(SkillRegistryError, match="letters, digits"):
        register_skill("bad name!", None, "a bad", create_information_desk_subtree)
    with pytest.raises(SkillRegistryError, match="callable"):
        register_skill("desk2", None, "a desk", "not a function")
    with pytest.raises(SkillRegistryError, match="no skill registered"):
        get_skill("vending_machine")


def test_information_desk_example_runs_in_the_small_world(desk_skill):
    # The root dispatches the new category; the bank and detector know it.
    root = create_root(TreeConfig())
    assert "information_desk?" in [n.name for n in root.iterate()]
    assert landmarks.DETECTOR_LABELS["information desk"] == "information_desk"

    h = SimHarness("small", start=(6.0, 1.2, 0.0), goal="101")
    try:
        # The desk stands where the nurse is (no desk body in this world; the nurse answers).
        desk = h.bank.upsert(Landmark(id="information_desk_0", category="information_desk",
                                      position=(9.0, 1.2, 1.0), floor=1, normal=math.pi))
        snap = h.bank.snapshot(h.robot.pose(), 1)
        assert {"name": "an information desk"} in snap.to_prompt_json().values()
        tree = desk_skill.factory(h.config)
        assert h.run(tree, max_time=60.0, landmark=desk.id) == Status.SUCCESS
        print(py_trees.display.unicode_tree(tree, show_status=True))
        note = h.bank.get(desk.id).info["note"]
        assert "West" in note, note
        h.bank.mark_visited(desk.id)
        assert h.bank.get(desk.id).json_name() == "Visited_an information desk"
    finally:
        h.close()
