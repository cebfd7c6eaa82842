"""The root tree (paper Fig. 2): low-level stream || episode guard || decision loop.

``create_root(config)`` needs no robot: trees are data, drawn by :mod:`reasonnav.trees.display`
and given their shared objects by ``BehaviourTree.setup(robot=..., bank=..., backend=..., ...)``.
"""

from __future__ import annotations

import py_trees

from reasonnav.behaviors.approach import Approach
from reasonnav.behaviors.checks import CheckGoalKnown, IsCategory, RecordSkill
from reasonnav.behaviors.choose_interaction import QUESTIONS
from reasonnav.behaviors.choose_landmark import ChooseLandmark
from reasonnav.behaviors.episode_guard import EpisodeGuard
from reasonnav.behaviors.listen import Listen
from reasonnav.behaviors.mark_visited import MarkVisited
from reasonnav.behaviors.scan360 import Scan360
from reasonnav.behaviors.select_nearest import SelectNearest
from reasonnav.behaviors.speak import Speak
from reasonnav.behaviors.stream import LowLevelStream
from reasonnav.behaviors.update_goal import UpdateGoal
from reasonnav.perception.landmarks import PERSON
from reasonnav.skills.registry import registered_skills
from reasonnav.trees.config import TreeConfig


def create_dispatch(config: TreeConfig) -> py_trees.behaviour.Behaviour:
    """Selector over the registered skills: the first whose category matches the choice runs."""
    children = []
    for spec in registered_skills():
        children.append(
            py_trees.composites.Sequence(
                name=f"{spec.category}?",
                memory=True,
                children=[IsCategory(spec.category), spec.factory(config)],
            )
        )
    return py_trees.composites.Selector(name="Dispatch on category", memory=True, children=children)


def create_decision_loop(config: TreeConfig) -> py_trees.behaviour.Behaviour:
    """Repeat forever: choose a landmark, run its skill (failures recorded), mark it visited.

    With nothing to choose, the robot turns around once to find landmarks.
    """
    dispatch = create_dispatch(config)
    run_skill = py_trees.composites.Selector(
        name="Run skill",
        memory=True,
        children=[
            py_trees.composites.Sequence(
                name="Skill", memory=True, children=[dispatch, RecordSkill(name="Record success", success=True)]
            ),
            RecordSkill(name="Record failure", success=False, reason_from=dispatch),
        ],
    )
    step = py_trees.composites.Sequence(
        name="Decide and act", memory=True, children=[ChooseLandmark(), run_skill, MarkVisited()]
    )
    look_around = py_trees.decorators.FailureIsSuccess(
        name="Look around (best effort)", child=Scan360(name="Look around", steps=config.scan_steps)
    )
    body = py_trees.composites.Selector(name="Decide or look around", memory=True, children=[step, look_around])
    return py_trees.decorators.Repeat(name="Decision loop", child=body, num_success=-1)


def create_startup_subtree(config: TreeConfig) -> py_trees.behaviour.Behaviour:
    """No goal given: find the nearest person, ask "How can I help you?" and parse the goal (appendix)."""
    find_person = py_trees.decorators.Retry(
        name="Find a person",
        num_failures=3,
        child=py_trees.composites.Selector(
            name="Person seen?",
            memory=True,
            children=[
                SelectNearest(PERSON),
                py_trees.composites.Sequence(
                    name="Look for people",
                    memory=True,
                    children=[Scan360(name="Scan for people", steps=config.scan_steps),
                              SelectNearest(PERSON, name="Nearest person after scan")],
                ),
            ],
        ),
    )
    return py_trees.composites.Sequence(
        name="Get task",
        memory=True,
        children=[
            find_person,
            Approach(name="Approach person", standoff=config.person_standoff),
            Speak(name="Ask for task", text=QUESTIONS[1], text_key=None),
            Listen(),
            UpdateGoal(name="Parse task"),
        ],
    )


def create_root(config: TreeConfig | None = None) -> py_trees.behaviour.Behaviour:
    """Build the whole tree.

    Args:
        config: tree configuration (defaults: the paper's).

    Returns:
        ``Parallel(SuccessOnOne)[LowLevelStream, EpisodeGuard, Mission]``: SUCCESS when the guard
        sees the goal read, FAILURE at the time limit (or if the task cannot be obtained).
    """
    config = config or TreeConfig()
    mission = py_trees.composites.Sequence(
        name="Mission",
        memory=True,
        children=[
            py_trees.composites.Selector(
                name="Task known?", memory=True, children=[CheckGoalKnown(), create_startup_subtree(config)]
            ),
            create_decision_loop(config),
        ],
    )
    return py_trees.composites.Parallel(
        name="ReasonNav",
        policy=py_trees.common.ParallelPolicy.SuccessOnOne(),
        children=[LowLevelStream(), EpisodeGuard(), mission],
    )
